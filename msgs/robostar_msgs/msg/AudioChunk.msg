# A chunk of PCM audio, published on /robostar/audio for the ASR node.

std_msgs/Header header        # stamp: capture time of the first sample [ROS time]; frame_id: source name
uint32 sample_rate            # samples per second per channel [Hz], > 0
uint8 channels                # number of interleaved channels, >= 1
int16[] samples               # interleaved signed 16-bit PCM, length = frames * channels; full scale 32767
