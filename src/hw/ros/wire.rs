//! What the messages mean to emns, whichever ROS carries them: the pose and currents
//! samples the tick reads, an agent's angles from its two bodies, the ECB block of a
//! command, and the bound on a received currents array ([`MAX_ROS_CURRENTS`]).

use crate::hw::mocap::angles_of_quat;

/// ECB block size (`int32[320] currents_mA`).
pub const ECB_CHANNELS: usize = 320;

/// The most currents a `mag_msgs/CurrentsStamped` may carry (an eMNS has at most 16 coils;
/// the bound keeps a damaged or hostile message from sizing an allocation).
pub const MAX_ROS_CURRENTS: usize = 64;

/// The pose handler: what a `geometry_msgs/TransformStamped` (header stamp `stamp_s`, unix
/// s; rotation `quat_wxyz`) makes of a pose slot (stamp, arrival, quaternion w x y z, then the
/// previous sample's six), or `None` when the pose is dropped: older than `max_latency_s` on
/// arrival (judged only when the clocks plausibly agree), or a quaternion that is not a
/// finite, non-zero rotation.
pub fn pose_sample_of(
    stamp_s: f64,
    quat_wxyz: [f64; 4],
    now_unix_s: f64,
    arrival_s: f64,
    max_latency_s: f64,
    previous: &[f64; 12],
) -> Option<[f64; 12]> {
    let lat = now_unix_s - stamp_s;
    // clocks plainly unsynchronised (or a zero stamp): judge by arrival only
    if (-1e-3..=5.0).contains(&lat) && lat > max_latency_s {
        return None;
    }
    let [w, x, y, z] = quat_wxyz;
    angles_of_quat(quat_wxyz)?;
    let o = previous;
    Some([
        stamp_s, arrival_s, w, x, y, z, o[0], o[1], o[2], o[3], o[4], o[5],
    ])
}

/// The measured-currents handler: a slot value (count, then up to 16 currents), or `None`
/// when the message holds a non-finite current (ignored: it would poison I²t and the log).
pub fn measured_sample_of(currents: &[f64]) -> Option<[f64; 17]> {
    if currents.iter().any(|i| !i.is_finite()) {
        return None;
    }
    let mut v = [0.0; 17];
    let k = currents.len().min(16);
    v[0] = k as f64;
    v[1..1 + k].copy_from_slice(&currents[..k]);
    Some(v)
}

/// One agent's angles `[α, β, φ, θ]` from its actuator and pendulum pose slots: the newest
/// capture both bodies have (vicon_bridge stamps every subject of a frame with the frame's
/// time; when the tick falls between the two messages of a frame, the earlier frame of the
/// one ahead is used). Returns the angles, the agent's freshness (the older arrival), the
/// newer arrival and its stamp, and the capture stamp of the pair (the pendulum's, unix s);
/// `None` when a quaternion is unusable.
pub fn agent_angles(a: &[f64; 12], p: &[f64; 12]) -> Option<([f64; 4], f64, f64, f64, f64)> {
    let same = |x: f64, y: f64| (x - y).abs() < 5e-4;
    let (a, p): (&[f64], &[f64]) = if same(a[0], p[0]) {
        (&a[..6], &p[..6])
    } else if same(a[6], p[0]) {
        (&a[6..], &p[..6])
    } else if same(a[0], p[6]) {
        (&a[..6], &p[6..])
    } else {
        (&a[..6], &p[..6])
    };
    let (al, be) = angles_of_quat([a[2], a[3], a[4], a[5]])?;
    let (ph, th) = angles_of_quat([p[2], p[3], p[4], p[5]])?;
    Some((
        [al, be, ph, th],
        a[1].min(p[1]),
        a[1].max(p[1]),
        a[0].max(p[0]),
        p[0],
    ))
}

/// The ECB block of a command: mA on the system's driver channels (`channels[k]` is coil
/// k's; a channel beyond the block is skipped), every other channel 0.
pub fn ecb_block_ma(currents_a: &[f64], channels: &[usize]) -> [i32; ECB_CHANNELS] {
    let mut block = [0; ECB_CHANNELS];
    for (i, &ch) in currents_a.iter().zip(channels) {
        if ch < ECB_CHANNELS {
            block[ch] = (i * 1000.0).round() as i32;
        }
    }
    block
}
