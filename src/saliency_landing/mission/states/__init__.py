"""The mission's states, one module per phase; a state's ``step`` returns the autopilot command."""
