"""The application layer: services that compose the lower layers for every front end."""
