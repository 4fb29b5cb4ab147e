//! When a datagram arrived: the kernel's receive timestamp (`SO_TIMESTAMPNS`), taken as
//! the packet reached the socket — not when a tick got round to reading it. The UDP
//! backend locks the tick's phase to the motion capture's frames with it
//! (`runtime::phase`).
//!
//! A datagram the kernel did not stamp on arrival gets the time of the read from it (Linux
//! turns receive stamping on system-wide with deferred work, so the first packets after
//! `enable` can come without): such a stamp equals the read time and is given as `None`,
//! never as an arrival.
//!
//! Invariants: no allocation; a socket or kernel without the option gives `None` stamps
//! and the datagrams as usual.

use std::net::UdpSocket;
use std::os::fd::AsRawFd;

/// Ask the kernel to stamp every datagram `sock` receives. False when it refuses.
pub fn enable(sock: &UdpSocket) -> bool {
    let on: libc::c_int = 1;
    // SAFETY: a valid descriptor and a c_int option value of the right size.
    unsafe {
        libc::setsockopt(
            sock.as_raw_fd(),
            libc::SOL_SOCKET,
            libc::SO_TIMESTAMPNS,
            (&on as *const libc::c_int).cast(),
            std::mem::size_of::<libc::c_int>() as libc::socklen_t,
        ) == 0
    }
}

/// Receive one datagram into `buf` without blocking (the socket is non-blocking): its length
/// and its arrival (CLOCK_MONOTONIC ns) when the kernel stamped it.
pub fn recv(sock: &UdpSocket, buf: &mut [u8]) -> std::io::Result<(usize, Option<u64>)> {
    // room for one timespec control message (aligned)
    let mut control = [0u64; 8];
    let mut iov = libc::iovec {
        iov_base: buf.as_mut_ptr().cast(),
        iov_len: buf.len(),
    };
    // SAFETY: msghdr is plain data; zeroed is a valid empty header.
    let mut msg: libc::msghdr = unsafe { std::mem::zeroed() };
    msg.msg_iov = &mut iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control.as_mut_ptr().cast();
    msg.msg_controllen = std::mem::size_of_val(&control) as _;
    // SAFETY: the header points at `buf` and `control`, both alive for the call.
    let n = unsafe { libc::recvmsg(sock.as_raw_fd(), &mut msg, 0) };
    if n < 0 {
        return Err(std::io::Error::last_os_error());
    }
    let read_at = crate::runtime::realtime::mono_ns();
    let mut stamp = None;
    // SAFETY: the CMSG macros walk the control buffer the kernel filled, within its length.
    unsafe {
        let mut c = libc::CMSG_FIRSTHDR(&msg);
        while !c.is_null() {
            if (*c).cmsg_level == libc::SOL_SOCKET && (*c).cmsg_type == libc::SCM_TIMESTAMPNS {
                let ts: libc::timespec = std::ptr::read_unaligned(libc::CMSG_DATA(c).cast());
                stamp = Some(realtime_to_mono(ts));
            }
            c = libc::CMSG_NXTHDR(&msg, c);
        }
    }
    // a stamp taken by the read itself is no arrival
    let stamp = stamp.filter(|&a| a + READ_STAMP_NS < read_at);
    Ok((n as usize, stamp))
}

/// A stamp this close to the read is the read's own (ns).
const READ_STAMP_NS: u64 = 20_000;

/// A CLOCK_REALTIME instant as CLOCK_MONOTONIC ns (by the two clocks' offset now).
fn realtime_to_mono(ts: libc::timespec) -> u64 {
    let stamp_ns = ts.tv_sec as i128 * 1_000_000_000 + ts.tv_nsec as i128;
    let real_now = crate::hw::protocol::unix_ns() as i128;
    let mono_now = crate::runtime::realtime::mono_ns() as i128;
    (mono_now - (real_now - stamp_ns).max(0)).max(0) as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_datagram_carries_its_arrival_before_it_is_read() {
        let rx = UdpSocket::bind("127.0.0.1:0").expect("bind");
        rx.set_nonblocking(true).expect("nb");
        assert!(enable(&rx));
        let tx = UdpSocket::bind("127.0.0.1:0").expect("bind");
        let mut buf = [0u8; 64];
        // the kernel may switch stamping on a moment after `enable`: those first datagrams
        // come unstamped (None, never the read time); soon after they are stamped
        let mut stamped = None;
        for _ in 0..40 {
            let before = crate::runtime::realtime::mono_ns();
            tx.send_to(b"frame", rx.local_addr().expect("addr"))
                .expect("send");
            let sent = crate::runtime::realtime::mono_ns();
            std::thread::sleep(std::time::Duration::from_millis(20));
            let (n, at) = recv(&rx, &mut buf).expect("a datagram");
            let read = crate::runtime::realtime::mono_ns();
            assert_eq!(&buf[..n], b"frame");
            if let Some(at) = at {
                stamped = Some((before, sent, at, read));
                break;
            }
        }
        let (before, sent, at, read) = stamped.expect("stamped within 40 datagrams");
        // it arrived when it was sent, ~20 ms before it was read
        assert!(read - at > 15_000_000, "{} ms", (read - at) as f64 * 1e-6);
        assert!(
            at + 1_000_000 > before && at < sent + 5_000_000,
            "arrival {at}, sent {before}–{sent}"
        );
        assert!(recv(&rx, &mut buf).is_err(), "nothing more: WouldBlock");
    }
}
