//! The ROS messages as emns decodes and encodes them: `mag_msgs/CurrentsStamped` with a bound
//! on its array ([`MAX_ROS_CURRENTS`]), and the pose and currents samples the tick reads.

use super::msg;
use crate::hw::mocap::angles_of_quat;

/// ECB block size (`int32[320] currents_mA`).
pub const ECB_CHANNELS: usize = 320;

/// The most currents a `mag_msgs/CurrentsStamped` may carry (an eMNS has at most 16 coils;
/// the bound keeps a damaged or hostile message from sizing an allocation).
pub const MAX_ROS_CURRENTS: usize = 64;

/// `mag_msgs/CurrentsStamped` as emns receives it: the same message on the wire (same type
/// name, definition and md5), decoded with [`MAX_ROS_CURRENTS`] as the bound on the array.
/// rosrust's generated decoder reserves whatever count the message claims (`float64[]`:
/// 4·10⁹ entries is a 32 GB allocation, an abort; tests/fuzz_regressions.rs).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CurrentsIn(pub msg::mag_msgs::CurrentsStamped);

impl rosrust::RosMsg for CurrentsIn {
    fn encode<W: std::io::Write>(&self, w: W) -> std::io::Result<()> {
        self.0.encode(w)
    }
    fn decode<R: std::io::Read>(mut r: R) -> std::io::Result<Self> {
        let header = msg::std_msgs::Header::decode(&mut r)?;
        let n = u32::decode(&mut r)? as usize;
        if n > MAX_ROS_CURRENTS {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!("mag_msgs/CurrentsStamped with {n} currents (at most {MAX_ROS_CURRENTS})"),
            ));
        }
        let mut currents = Vec::with_capacity(n);
        for _ in 0..n {
            currents.push(f64::decode(&mut r)?);
        }
        Ok(CurrentsIn(msg::mag_msgs::CurrentsStamped {
            header,
            currents,
        }))
    }
}

impl rosrust::Message for CurrentsIn {
    fn msg_definition() -> String {
        msg::mag_msgs::CurrentsStamped::msg_definition()
    }
    fn md5sum() -> String {
        msg::mag_msgs::CurrentsStamped::md5sum()
    }
    fn msg_type() -> String {
        msg::mag_msgs::CurrentsStamped::msg_type()
    }
}

/// The pose handler: what a `geometry_msgs/TransformStamped` makes of a pose slot (stamp,
/// arrival, quaternion w x y z, then the previous sample's six), or `None` when the pose is
/// dropped: older than `max_latency_s` on arrival (judged only when the clocks plausibly
/// agree), or a quaternion that is not a finite, non-zero rotation.
pub fn pose_sample(
    m: &msg::geometry_msgs::TransformStamped,
    now_unix_s: f64,
    arrival_s: f64,
    max_latency_s: f64,
    previous: &[f64; 12],
) -> Option<[f64; 12]> {
    let stamp = m.header.stamp.nanos() as f64 * 1e-9;
    let lat = now_unix_s - stamp;
    // clocks plainly unsynchronised (or a zero stamp): judge by arrival only
    if (-1e-3..=5.0).contains(&lat) && lat > max_latency_s {
        return None;
    }
    let q = &m.transform.rotation;
    angles_of_quat([q.w, q.x, q.y, q.z])?;
    let o = previous;
    Some([
        stamp, arrival_s, q.w, q.x, q.y, q.z, o[0], o[1], o[2], o[3], o[4], o[5],
    ])
}

/// The measured-currents handler: a slot value (count, then up to 16 currents), or `None`
/// when the message holds a non-finite current (ignored: it would poison I²t and the log).
pub fn measured_sample(m: &msg::mag_msgs::CurrentsStamped) -> Option<[f64; 17]> {
    if m.currents.iter().any(|i| !i.is_finite()) {
        return None;
    }
    let mut v = [0.0; 17];
    let k = m.currents.len().min(16);
    v[0] = k as f64;
    v[1..1 + k].copy_from_slice(&m.currents[..k]);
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

pub(super) fn ecb_block(
    frame_id: &str,
    currents_a: &[f64],
    channels: &[usize],
) -> msg::ecb_msgs::CurrentsBlockStamped {
    let mut m = msg::ecb_msgs::CurrentsBlockStamped::default();
    m.header.frame_id = frame_id.to_string();
    m.header.stamp = rosrust::Time::from_nanos(crate::hw::protocol::unix_ns() as i64);
    for (i, &ch) in currents_a.iter().zip(channels) {
        if ch < ECB_CHANNELS {
            m.block.currents_mA[ch] = (i * 1000.0).round() as i32;
        }
    }
    m.block.direct = false;
    m
}

pub(super) fn currents_msg(frame_id: &str, currents_a: &[f64]) -> msg::mag_msgs::CurrentsStamped {
    let mut m = msg::mag_msgs::CurrentsStamped::default();
    m.header.frame_id = frame_id.to_string();
    m.header.stamp = rosrust::Time::from_nanos(crate::hw::protocol::unix_ns() as i64);
    m.currents = currents_a.to_vec();
    m
}
