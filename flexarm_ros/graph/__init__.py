"""The node graph: launch files, process supervision, intra-process delivery, domains."""
