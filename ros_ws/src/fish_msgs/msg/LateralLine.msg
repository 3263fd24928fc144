# One sample of the lateral line: pressure sensors fixed on the body surface.
# Pressures are absolute, in Pa, as sensor_msgs/FluidPressure defines them.
# Sensor positions are in the body frame header.frame_id ("base_link": x forward, y left).

std_msgs/Header header                 # stamp: sampling time; frame_id: body frame
float64[] pressure                     # absolute pressure at each sensor [Pa]
float64[] variance                     # per-sensor variance [Pa^2]; 0 = unknown
geometry_msgs/Point[] sensor_positions # sensor locations in the body frame [m] (z = 0)
float64 ambient_pressure               # far-field static pressure p_inf the gauge values refer to [Pa]
float64 sample_rate                    # nominal sampling rate [Hz]
