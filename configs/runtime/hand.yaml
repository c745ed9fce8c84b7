# The hand teleop pipeline (runtime/hand_pipeline.h): depth frame -> crop -> network ->
# post-processing -> hand command. Angles in rad, times in s, as the key names say. Unknown keys
# are rejected with the closest valid key.
loop:
  rate_hz: 10            # the hand's trajectory control rate (docs/paper_facts.md section 6)
  stale_after_s: 0.3     # no new frame for this long: the last command holds
postprocess:             # runtime/hand_postprocess.h: the filter, then clamping to the model's
                         # joint limits, the coupling, the cap
  one_euro:              # per-joint One-Euro filter (Casiez et al. 2012)
    enabled: true
    min_cutoff_hz: 1.0   # cutoff of a still joint: lower smooths more, lags more
    beta: 0.5            # cutoff increase per rad/s of joint speed: higher follows fast motion
    d_cutoff_hz: 1.0     # cutoff of the speed estimate
  coupling:              # one motor drives J0 = J1 + J2 of a finger, with J1 <= J2: a pair with
    enabled: true        # J1 > J2 is set to J1 = J2 = J0 / 2 (docs/paper_facts.md section 3)
    pairs: [[rh_FFJ1, rh_FFJ2], [rh_MFJ1, rh_MFJ2], [rh_RFJ1, rh_RFJ2], [rh_LFJ1, rh_LFJ2]]
  max_step_rad: 0.2      # the most a joint moves per command (2 rad/s at 10 Hz); 0: no cap
