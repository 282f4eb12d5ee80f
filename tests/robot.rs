//! Tests of the robot plant.
