"""The simulated world (Sec. III): the robot, its actions, scenes of objects and the room,
and the Bullet physics and ray casting that decide what happens."""
