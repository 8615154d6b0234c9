"""rus_cli: ``rus2``, the everyday subset of the ``ros2`` command line for a graph without ros2cli.

The PyPI wheels of ROS 2 Jazzy bring no ros2cli. ``rus2`` speaks the same words for nodes,
topics, parameters and services (``rus2 param set /force_admittance force_target_n 2.0``), and
hands the whole command line to ``ros2`` where a real one is on PATH. See ``rus_cli/README.md``.

Argument parsing, value parsing, message YAML, QoS choice and rate statistics import no ROS;
:mod:`rus_cli.graph_node` is the one short-lived node that talks to the graph.
"""
