"""Shared node plumbing: QoS by data class, parameter schemas, the Jazzy node main."""
