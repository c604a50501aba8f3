"""The library domain of Xiao, Yang and Mao (2023): deliver books from shelves to tables.

`domain.pddl` and `behaviors.yaml` are the domain; `domain.py` holds its one hook (which trips
a delivery plan can make). Nothing is imported here, so that finding the folder is cheap.
"""
