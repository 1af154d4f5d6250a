"""References the units are held against, sharing no code with them but the physics layer:
the monolithic scipy integration, the accuracy metric, the FMI cross-check folders.
Host side (numpy, scipy, fmpy)."""
