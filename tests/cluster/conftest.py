"""The cluster test starts and stops its own Ray head; it runs after every other test so that its
start-up (which briefly loads both cores) does not slow the timed tests."""


def pytest_collection_modifyitems(session, config, items):
    last = [item for item in items if item.get_closest_marker("ray_cluster")]
    rest = [item for item in items if not item.get_closest_marker("ray_cluster")]
    items[:] = rest + last


def pytest_configure(config):
    config.addinivalue_line("markers", "ray_cluster: starts its own Ray head node; runs last")
