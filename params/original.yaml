# The plain suspension (no absorber): the study's baseline.
/**:
  ros__parameters:
    absorber: original
