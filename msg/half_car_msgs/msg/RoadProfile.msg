# Road height under the wheels, for a plant whose road.source is 'topic'.
# header.stamp is the time the sample applies to; the plant interpolates linearly between
# samples and holds the newest one.
std_msgs/Header header

float64 front   # road height under the front wheel [m], positive up
float64 rear    # road height under the rear wheel [m]; used only when has_rear is true
bool has_rear   # false: the rear wheel sees the front profile delayed by (lf+lr)/speed
