"""Domain definitions: a PDDL domain plus the behavior specs that map its actions to skills."""
