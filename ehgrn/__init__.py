"""ehgrn: an evolving hierarchical gene regulatory network for swarm entrapment, on MuJoCo."""

__version__ = "0.1.0"
