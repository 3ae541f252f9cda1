"""The cluster tests' port picker: a node whose components share a port fails to start (seen once in CI)."""

from tests.cluster.ray_nodes import NODE_PORT_OPTIONS, LocalCluster, free_ports


def test_free_ports_are_distinct_and_avoid_the_ports_already_given():
    taken: set[int] = set()
    first = free_ports(50, taken)
    second = free_ports(50, taken)
    assert len(set(first)) == 50 and len(set(second)) == 50
    assert not set(first) & set(second)
    assert taken == set(first) | set(second)


def test_a_clusters_nodes_never_share_a_port():
    cluster = LocalCluster()
    head_ports, head_options = cluster._node_port_args("gcs", "dashboard", "client")
    _, worker_options = cluster._node_port_args()
    options = head_options + worker_options
    assert len(options) == 2 * len(NODE_PORT_OPTIONS)
    ports = head_ports + [int(option.split("=")[1]) for option in options]
    assert len(set(ports)) == len(ports)
