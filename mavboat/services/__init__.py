"""MAVLink microservices, one module each (heartbeat, telemetry, commands, parameters, ...)."""
