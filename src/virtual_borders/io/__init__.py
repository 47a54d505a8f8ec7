"""File formats: map_server maps, calibration, the border registry, Nav2 masks, pictures."""
