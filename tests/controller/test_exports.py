import instructo.controller as controller


def test_the_public_surface_is_exactly_its_all():
    assert controller.__all__ == ["ControllerStatus", "MainTree", "TaskController", "TickRecord"]
    assert all(hasattr(controller, name) for name in controller.__all__)
