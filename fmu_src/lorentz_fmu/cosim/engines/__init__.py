"""Other co-simulation engines that run this project's SSP package (not bundled into the
FMUs' runtime path)."""
