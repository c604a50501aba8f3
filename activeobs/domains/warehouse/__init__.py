"""A warehouse: a robot brings parcels from the racks to the docks, while workers move parcels
from rack to rack. One navigation behavior drives anywhere; parcels are `stored` in a bay.
Nothing is imported here, so that finding the folder is cheap.
"""
