# The scripted controller reading the features' pixel entries about the sensor's centre, as
# the env writes them (the default reads them about the principal point, half a pixel off,
# as the published tables were made): ebvs-eval --policy ebvs:configs/policy/exact_pixels.yaml
pixel_origin: sensor_centre
