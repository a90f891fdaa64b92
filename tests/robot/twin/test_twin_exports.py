import importlib
import pkgutil

import instructo.robot.twin as twin_package


def test_the_public_surface_is_exactly_the_intended_names():
    assert sorted(twin_package.__all__) == [
        "BrickSpec",
        "CameraSpec",
        "DrakeTwin",
        "Faults",
        "GraspSpec",
        "InjectedFault",
        "Scene",
        "SceneError",
        "SceneObject",
        "ToolSpec",
        "TwinConfig",
        "TwinSnapshot",
        "WorkspaceSpec",
        "default_scene_path",
        "load_scene",
    ]
    for name in twin_package.__all__:
        assert getattr(twin_package, name) is not None


def test_every_module_declares_what_it_exports():
    for module in pkgutil.iter_modules(twin_package.__path__):
        loaded = importlib.import_module(f"{twin_package.__name__}.{module.name}")
        assert loaded.__doc__, module.name
        for name in loaded.__all__:
            assert hasattr(loaded, name), (module.name, name)
