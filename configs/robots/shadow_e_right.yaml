# Retargeting map for the right Shadow hand E (builtin:shadow_e_right, and the real E3M5 URDF,
# whose link and joint names are the same). Schema: docs/new_robot_hand.md.
robot: builtin:shadow_e_right
human_hand: right
palm_link: rh_palm

# BigHand keypoint -> robot point (a link name: its frame origin; or {link, point: [x, y, z]}).
# The fingers' points are the joint axes (rh_ffproximal = J3 / MCP, rh_ffmiddle = J2 / PIP,
# rh_ffdistal = J1 / DIP) and the fingertip frames; the thumb's are its base (THJ4/THJ5), the
# THJ2/THJ3 joint, THJ1 and the tip, as the human thumb's CMC, MCP, IP and tip.
keypoints:
  Wrist: rh_wrist
  TMCP: rh_thproximal
  TPIP: rh_thmiddle
  TDIP: rh_thdistal
  TTIP: rh_thtip
  IMCP: rh_ffproximal
  IPIP: rh_ffmiddle
  IDIP: rh_ffdistal
  ITIP: rh_fftip
  MMCP: rh_mfproximal
  MPIP: rh_mfmiddle
  MDIP: rh_mfdistal
  MTIP: rh_mftip
  RMCP: rh_rfproximal
  RPIP: rh_rfmiddle
  RDIP: rh_rfdistal
  RTIP: rh_rftip
  PMCP: rh_lfproximal
  PPIP: rh_lfmiddle
  PDIP: rh_lfdistal
  PTIP: rh_lftip

# z = mean direction wrist -> MCP-middle, MCP-ring (docs/paper_facts.md section 4); x from ring to index
# MCP (both fixed in the Shadow palm; the little finger's knuckle moves with LFJ5).
palm_frame:
  wrist: Wrist
  forward: [MMCP, RMCP]
  radial: [RMCP, IMCP]

# Goals (BioIK's, docs/paper_facts.md section 4): tips 1, middle links 0.2, proximal links' z axes and the
# thumb middle's 0.1.
fingers:
  thumb:
    chain: [TMCP, TPIP, TDIP, TTIP]
    position_goals: {TTIP: 1.0, TPIP: 0.2}
    direction_goals:
      rh_thproximal: {axis: [0, 0, 1], from: TMCP, to: TPIP, weight: 0.1}
      rh_thmiddle: {axis: [0, 0, 1], from: TPIP, to: TDIP, weight: 0.1}
  index:
    chain: [IMCP, IPIP, IDIP, ITIP]
    position_goals: {ITIP: 1.0, IPIP: 0.2}
    direction_goals:
      rh_ffproximal: {axis: [0, 0, 1], from: IMCP, to: IPIP, weight: 0.1}
  middle:
    chain: [MMCP, MPIP, MDIP, MTIP]
    position_goals: {MTIP: 1.0, MPIP: 0.2}
    direction_goals:
      rh_mfproximal: {axis: [0, 0, 1], from: MMCP, to: MPIP, weight: 0.1}
  ring:
    chain: [RMCP, RPIP, RDIP, RTIP]
    position_goals: {RTIP: 1.0, RPIP: 0.2}
    direction_goals:
      rh_rfproximal: {axis: [0, 0, 1], from: RMCP, to: RPIP, weight: 0.1}
  little:
    # The knuckle moves with LFJ5: the goals hang from where it is (anchor: moving, the default).
    chain: [PMCP, PPIP, PDIP, PTIP]
    position_goals: {PTIP: 1.0, PPIP: 0.2}
    direction_goals:
      rh_lfproximal: {axis: [0, 0, 1], from: PMCP, to: PPIP, weight: 0.1}

# Wrist joints fixed at 0 (docs/paper_facts.md section 4).
fixed_joints: {rh_WRJ2: 0.0, rh_WRJ1: 0.0}

# The release's limits (docs/paper_facts.md section 3), narrower than the URDF's, so every label lies in
# the range the network's joint head maps to.
joint_limits:
  rh_FFJ4: [-0.349, 0.349]
  rh_FFJ3: [0.0, 1.571]
  rh_FFJ2: [0.0, 1.571]
  rh_FFJ1: [0.0, 1.571]
  rh_LFJ5: [0.0, 0.785]
  rh_LFJ4: [-0.349, 0.349]
  rh_LFJ3: [0.0, 1.571]
  rh_LFJ2: [0.0, 1.571]
  rh_LFJ1: [0.0, 1.571]
  rh_MFJ4: [-0.349, 0.349]
  rh_MFJ3: [0.0, 1.571]
  rh_MFJ2: [0.0, 1.571]
  rh_MFJ1: [0.0, 1.571]
  rh_RFJ4: [-0.349, 0.349]
  rh_RFJ3: [0.0, 1.571]
  rh_RFJ2: [0.0, 1.571]
  rh_RFJ1: [0.0, 1.571]
  rh_THJ5: [-1.047, 1.047]
  rh_THJ4: [0.0, 1.222]
  rh_THJ3: [-0.209, 0.209]
  rh_THJ2: [-0.524, 0.524]
  rh_THJ1: [0.0, 1.571]

# J1 <= J2 on the four fingers (one tendon drives J0 = J1 + J2): joint: the joint it may not exceed.
couplings: {rh_FFJ1: rh_FFJ2, rh_MFJ1: rh_MFJ2, rh_RFJ1: rh_RFJ2, rh_LFJ1: rh_LFJ2}

# Capsules along the phalanges (link z axes), about 1.5 mm inside the links' surfaces, so that
# fingers resting side by side (22 mm apart at the knuckles) do not count as colliding and only
# real interpenetration is pushed apart; the proximal ones start 10 mm above the knuckle.
collision:
  mode: when_colliding
  weight: 10.0
  margin_m: 0.0
  capsules:
    th_proximal: {link: rh_thproximal, from: [0, 0, 0.012], to: [0, 0, 0.038], radius_m: 0.0095, group: th}
    th_middle: {link: rh_thmiddle, from: [0, 0, 0], to: [0, 0, 0.032], radius_m: 0.009, group: th}
    th_distal: {link: rh_thdistal, from: [0, 0, 0], to: [0, 0, 0.018], radius_m: 0.008, group: th}
    ff_proximal: {link: rh_ffproximal, from: [0, 0, 0.010], to: [0, 0, 0.045], radius_m: 0.0085, group: ff}
    ff_middle: {link: rh_ffmiddle, from: [0, 0, 0], to: [0, 0, 0.025], radius_m: 0.008, group: ff}
    ff_distal: {link: rh_ffdistal, from: [0, 0, 0], to: [0, 0, 0.017], radius_m: 0.0075, group: ff}
    mf_proximal: {link: rh_mfproximal, from: [0, 0, 0.010], to: [0, 0, 0.045], radius_m: 0.0085, group: mf}
    mf_middle: {link: rh_mfmiddle, from: [0, 0, 0], to: [0, 0, 0.025], radius_m: 0.008, group: mf}
    mf_distal: {link: rh_mfdistal, from: [0, 0, 0], to: [0, 0, 0.017], radius_m: 0.0075, group: mf}
    rf_proximal: {link: rh_rfproximal, from: [0, 0, 0.010], to: [0, 0, 0.045], radius_m: 0.0085, group: rf}
    rf_middle: {link: rh_rfmiddle, from: [0, 0, 0], to: [0, 0, 0.025], radius_m: 0.008, group: rf}
    rf_distal: {link: rh_rfdistal, from: [0, 0, 0], to: [0, 0, 0.017], radius_m: 0.0075, group: rf}
    lf_proximal: {link: rh_lfproximal, from: [0, 0, 0.010], to: [0, 0, 0.045], radius_m: 0.0085, group: lf}
    lf_middle: {link: rh_lfmiddle, from: [0, 0, 0], to: [0, 0, 0.025], radius_m: 0.008, group: lf}
    lf_distal: {link: rh_lfdistal, from: [0, 0, 0], to: [0, 0, 0.017], radius_m: 0.0075, group: lf}

# The output joint vector: the 22 joints in the release order (docs/paper_facts.md section 3).
output_joints: [rh_FFJ4, rh_FFJ3, rh_FFJ2, rh_FFJ1, rh_LFJ5, rh_LFJ4, rh_LFJ3, rh_LFJ2, rh_LFJ1,
                rh_MFJ4, rh_MFJ3, rh_MFJ2, rh_MFJ1, rh_RFJ4, rh_RFJ3, rh_RFJ2, rh_RFJ1,
                rh_THJ5, rh_THJ4, rh_THJ3, rh_THJ2, rh_THJ1]
