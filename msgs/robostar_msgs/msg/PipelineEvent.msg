# Progress of one utterance through the graph, published on /robostar/events by every
# stage. Used by say.py --wait, the latency benchmark and the demo summary.

uint8 QUEUED = 0
uint8 STARTED = 1
uint8 FINISHED = 2
uint8 FAILED = 3
uint8 DROPPED = 4

std_msgs/Header header        # stamp: when the event happened [ROS time]
string utterance_id           # sentence id assigned by the generator ("" before it is assigned)
string stage                  # "asr", "generator", "retarget" or "controller"
uint8 state                   # one of the constants above
string text                   # the sentence this event is about
string detail                 # human-readable detail: error text, counts, latencies
