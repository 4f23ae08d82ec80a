"""A one-tripod scene that plans in milliseconds, shared by the trajectory-export and benchmark tests."""

from scene_text import tripod_robot

ONE_TRIPOD = """
name = "one-tripod"
length_unit = "m"
[planning]
time = 10.0
seed = 3
""" + tripod_robot(
    "tripod", '"platform.x" = 5, "platform.y" = 30, "platform.z" = 23',
    '"platform.x" = 18, "platform.y" = 24, "platform.z" = 36') + """[[obstacles]]
name = "block"
shape = "box"
size = [0.1, 0.1, 0.1]
pose = { translation = [0.6, 0.6, 0.05] }
"""
