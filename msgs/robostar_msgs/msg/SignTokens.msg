# Multi-scale, part-wise FSQ motion tokens for one sentence (paper sec. 3.1-3.2).
#
# Published by robostar_generator on /robostar/sign_tokens. The token pyramid has one
# scale per temporal divisor d_m, coarse to fine; at every scale the three part streams
# (body incl. face, left hand, right hand) have the same length L_m. Each part array holds
# the tokens present of every scale concatenated coarse -> fine: scale m occupies
# [sum(present[:m]), sum(present[:m+1])), present = scale_available, or (when that is empty)
# scale_lengths with the last entry replaced by finest_available.
#
# Streaming: the generator may publish the same utterance several times while the finest
# scale is being produced; the finest scale holds only its first `finest_available` tokens
# and `complete` is false. With wavefront decoding (finest tokens start before the coarser
# scales are finished) the coarser scales are prefixes too and `scale_available` says how
# many tokens of each are present. The last message of an utterance has complete = true,
# finest_available = finest_length and every scale in full. Its finest scale may be longer than
# the earlier messages' finest_length: the generator's sign check put the signs of words the
# motion left out after the tokens already sent (those stay its prefix; the coarser scales are
# rebuilt from the new finest scale), so a receiver takes the complete message's lengths.

std_msgs/Header header        # stamp: when this message was produced [ROS time]; frame_id unused
string utterance_id           # id of the sentence, unique per generator run (e.g. "gen-0007")
string text                   # the source sentence, as received on /robostar/text
string model_id               # checkpoint that produced the tokens (name + short sha256)
float64 text_received         # when the generator received the sentence [ROS time, s]; 0 = unknown
                              # (the retargeter's lag policy counts from it)
float32 motion_fps            # frame rate of the motion the tokens decode to [frames/s]
uint16 frames_per_token       # motion frames per finest-scale token (tokenizer compression, 4)
uint16 body_vocab_size        # number of body codes K_B (96 for FSQ levels 4,4,6)
uint16 hand_vocab_size        # number of codes per hand K_H (192 for FSQ levels 4,6,8)
uint16[] scale_divisors       # d_m per scale, coarse -> fine, e.g. [8, 4, 2, 1]
uint32[] scale_lengths        # L_m = max(1, ceil(L_M / d_m)) per scale, coarse -> fine [tokens]
uint32 finest_length          # L_M, the (predicted or requested) finest-scale length [tokens]
uint32 finest_available       # finest-scale tokens present in this message (<= finest_length)
bool complete                 # true on the last message of the utterance
uint16[] body_tokens          # body code ids in [0, body_vocab_size), all scales concatenated
uint16[] left_hand_tokens     # left-hand code ids in [0, hand_vocab_size), same layout
uint16[] right_hand_tokens    # right-hand code ids in [0, hand_vocab_size), same layout
uint32[] scale_available      # tokens present per scale, coarse -> fine (see above); empty = every
                              # coarser scale complete and the finest holds finest_available

# Fingerspelling (words the sign dictionary lacks, names included): after decoding, each word is
# fingerspelled letter by letter into the motion before decoded frame spelled_at_frames[i]
# (at motion_fps; the decoder may move it by up to 0.25 s to a quiet frame). Same length.
string[] spelled_words        # words to fingerspell, as written (letters and digits are spelled)
uint32[] spelled_at_frames    # decoded-motion frame before which each word goes, <= finest_length * frames_per_token
