"""MAVLink endpoints and the router that ties them to the services."""
