# A decoded human sign motion in the project's one motion format: the 133-D SMPL-X
# representation (axis-angle, radians), row-major, at `fps`.
#
# Dims per frame: 0:30 body joints 12-21 (neck, L/R collar, head, L/R shoulder, L/R elbow,
# L/R wrist), 30:75 left hand (15 joints), 75:120 right hand, 120:123 jaw, 123:133
# expression. Published on /robostar/motion so a dataset clip can be played on the robot
# without the generator, and by the retarget node (decoded tokens) for recording.

std_msgs/Header header        # stamp: when the clip was produced [ROS time]
string utterance_id           # sentence id (same as SignTokens.utterance_id when decoded from tokens)
string text                   # sentence or gloss the clip signs, may be empty
float32 fps                   # frame rate [frames/s], > 0
uint32 num_frames             # T, number of frames
uint16 dim                    # per-frame dimension; must be 133
float32[] data                # T * dim values, frame-major; SMPL-X axis-angle [rad], expression unitless
