"""The UAV's mission state machine and the ASV's helipad station (pure logic, no simulator)."""
