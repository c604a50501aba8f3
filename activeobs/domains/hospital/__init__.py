"""A hospital: a robot takes medicine from pharmacy cabinets to patients, who walk between rooms.
The destination of a delivery, where the patient is, is itself an observable fact that goes
stale fast. Nothing is imported here, so that finding the folder is cheap.
"""
