//! cli/robot: the `tensile ports` and `tensile sim` subcommands (owned by the robot work).
