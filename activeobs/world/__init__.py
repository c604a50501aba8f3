"""Static world model the robot knows: poses, the floor plan, places, path planning."""
