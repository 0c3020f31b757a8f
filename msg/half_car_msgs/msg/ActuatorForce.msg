# Force of an actuator acting between body and wheel, per axle, added to the passive
# suspension. Positive extends the suspension: pushes the body up and the wheel down.
# The plant holds the last command and falls back to zero after actuator_timeout_s.
std_msgs/Header header

float64 front   # [N]
float64 rear    # [N]
