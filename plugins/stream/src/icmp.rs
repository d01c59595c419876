//! Targets that answer "port unreachable" or "host unreachable" (ICMP), so that the
//! server stops sending to them at once. A UDP socket that is not connected ignores
//! such answers unless `IP_RECVERR` is set (Linux); then each one is queued on the
//! socket's error queue with the destination of the datagram that caused it, and read
//! from there with `MSG_ERRQUEUE`.
//!
//! With `IP_RECVERR` the kernel also reports the latest such error to the next send on
//! the socket, whichever client that send is for (and takes it off the socket): a
//! datagram that fails so is sent again ([`send_again`]), so that one client's answer
//! never costs another client a line.

use std::io;
use std::net::{Ipv4Addr, SocketAddrV4, UdpSocket};
use std::time::Duration;

/// What a target's answer says.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Unreachable {
    /// Nothing listens on that port.
    Port(SocketAddrV4),
    /// The host (or its network) cannot be reached.
    Host(Ipv4Addr),
}

/// What [`wait`] found.
pub(crate) struct Ready {
    pub request: bool,
    pub errors: bool,
}

#[cfg(target_os = "linux")]
mod linux {
    use super::*;
    use std::os::fd::AsRawFd;

    /// Asks the kernel to queue the ICMP errors that datagrams from `socket` cause.
    pub fn report_errors(socket: &UdpSocket) -> io::Result<()> {
        let on: libc::c_int = 1;
        let set = |level, option| {
            // SAFETY: `on` is a live c_int and its size is passed with it; the kernel
            // only reads it.
            let done = unsafe {
                libc::setsockopt(
                    socket.as_raw_fd(),
                    level,
                    option,
                    (&on as *const libc::c_int).cast(),
                    std::mem::size_of::<libc::c_int>() as libc::socklen_t,
                )
            };
            if done == 0 {
                Ok(())
            } else {
                Err(io::Error::last_os_error())
            }
        };
        if socket.local_addr()?.is_ipv6() {
            // a dual-stack socket: ICMPv6 errors, and ICMP errors of its IPv4 clients
            set(libc::SOL_IPV6, libc::IPV6_RECVERR)?;
        }
        set(libc::SOL_IP, libc::IP_RECVERR)
    }

    /// Waits up to `timeout` for a request or a queued error.
    pub fn wait(socket: &UdpSocket, timeout: Duration) -> Ready {
        let mut poll = libc::pollfd {
            fd: socket.as_raw_fd(),
            events: libc::POLLIN,
            revents: 0,
        };
        let millis = timeout.as_millis().min(i32::MAX as u128) as libc::c_int;
        // SAFETY: one live pollfd, and the count says one.
        let ready = unsafe { libc::poll(&mut poll, 1, millis) };
        if ready <= 0 {
            return Ready {
                request: false,
                errors: false,
            };
        }
        Ready {
            request: poll.revents & libc::POLLIN != 0,
            errors: poll.revents & libc::POLLERR != 0,
        }
    }

    /// Reads every queued error, calling `found` for each unreachable target.
    pub fn drain(socket: &UdpSocket, mut found: impl FnMut(Unreachable)) {
        loop {
            // SAFETY: all-zero is a valid sockaddr_storage (plain integers).
            let mut name: libc::sockaddr_storage = unsafe { std::mem::zeroed() };
            // the datagram's own bytes are not needed: a few are read, the rest cut
            let mut payload = [0u8; 16];
            let mut iov = libc::iovec {
                iov_base: payload.as_mut_ptr().cast(),
                iov_len: payload.len(),
            };
            // u64s, so that the control messages are aligned as cmsghdr needs
            let mut control = [0u64; 64];
            // SAFETY: all-zero is a valid msghdr (null pointers, zero lengths).
            let mut message: libc::msghdr = unsafe { std::mem::zeroed() };
            message.msg_name = (&mut name as *mut libc::sockaddr_storage).cast();
            message.msg_namelen = std::mem::size_of::<libc::sockaddr_storage>() as _;
            message.msg_iov = &mut iov;
            message.msg_iovlen = 1;
            message.msg_control = control.as_mut_ptr().cast();
            message.msg_controllen = std::mem::size_of_val(&control) as _;
            // SAFETY: every pointer in `message` points at a live buffer of the length
            // given beside it, all of them outliving the call; the kernel writes within
            // those lengths and sets them to what it wrote.
            let read = unsafe {
                libc::recvmsg(
                    socket.as_raw_fd(),
                    &mut message,
                    libc::MSG_ERRQUEUE | libc::MSG_DONTWAIT,
                )
            };
            if read < 0 {
                // the queue is empty (or the socket gone): nothing more to read
                return;
            }
            let Some(destination) = destination(&name, message.msg_namelen) else {
                continue;
            };
            if let Some(unreachable) = unreachable(&message, destination) {
                found(unreachable);
            }
        }
    }

    /// The IPv4 destination in a `recvmsg` name (an IPv4-mapped one on a dual-stack
    /// socket).
    fn destination(name: &libc::sockaddr_storage, len: libc::socklen_t) -> Option<SocketAddrV4> {
        let len = len as usize;
        match name.ss_family as libc::c_int {
            libc::AF_INET if len >= std::mem::size_of::<libc::sockaddr_in>() => {
                // SAFETY: the kernel wrote a sockaddr_in here (its family and length
                // say so), and sockaddr_storage is aligned for every sockaddr.
                let v4 = unsafe {
                    &*(name as *const libc::sockaddr_storage).cast::<libc::sockaddr_in>()
                };
                Some(SocketAddrV4::new(
                    Ipv4Addr::from(u32::from_be(v4.sin_addr.s_addr)),
                    u16::from_be(v4.sin_port),
                ))
            }
            libc::AF_INET6 if len >= std::mem::size_of::<libc::sockaddr_in6>() => {
                // SAFETY: as above, a sockaddr_in6.
                let v6 = unsafe {
                    &*(name as *const libc::sockaddr_storage).cast::<libc::sockaddr_in6>()
                };
                let ip = std::net::Ipv6Addr::from(v6.sin6_addr.s6_addr).to_ipv4_mapped()?;
                Some(SocketAddrV4::new(ip, u16::from_be(v6.sin6_port)))
            }
            _ => None,
        }
    }

    /// What the error message's `sock_extended_err` says about `destination`, if it is
    /// an ICMP (or ICMPv6) unreachable.
    fn unreachable(message: &libc::msghdr, destination: SocketAddrV4) -> Option<Unreachable> {
        // SAFETY: `message` was filled by recvmsg: its control pointer and length
        // describe the control messages the kernel wrote, which the CMSG macros walk
        // within that length.
        let mut cmsg = unsafe { libc::CMSG_FIRSTHDR(message) };
        while !cmsg.is_null() {
            // SAFETY: non-null, within the control buffer (CMSG_FIRSTHDR/NXTHDR check).
            let header = unsafe { &*cmsg };
            let is_error = matches!(
                (header.cmsg_level, header.cmsg_type),
                (libc::SOL_IP, libc::IP_RECVERR) | (libc::SOL_IPV6, libc::IPV6_RECVERR)
            );
            let room = header.cmsg_len as usize;
            // SAFETY: CMSG_LEN(0) is a constant computation on no memory.
            let needed =
                unsafe { libc::CMSG_LEN(std::mem::size_of::<libc::sock_extended_err>() as u32) }
                    as usize;
            if is_error && room >= needed {
                // SAFETY: an IP_RECVERR control message holds a sock_extended_err
                // (its length checked above); read unaligned, as the data of a cmsg
                // need not be aligned for it.
                let error = unsafe {
                    std::ptr::read_unaligned(
                        libc::CMSG_DATA(cmsg).cast::<libc::sock_extended_err>(),
                    )
                };
                let from_icmp = matches!(
                    error.ee_origin,
                    libc::SO_EE_ORIGIN_ICMP | libc::SO_EE_ORIGIN_ICMP6
                );
                return match error.ee_errno as libc::c_int {
                    libc::ECONNREFUSED if from_icmp => Some(Unreachable::Port(destination)),
                    libc::EHOSTUNREACH | libc::ENETUNREACH if from_icmp => {
                        Some(Unreachable::Host(*destination.ip()))
                    }
                    _ => None,
                };
            }
            // SAFETY: as CMSG_FIRSTHDR above.
            cmsg = unsafe { libc::CMSG_NXTHDR(message, cmsg) };
        }
        None
    }

    /// Whether a datagram whose send failed with `error` (after `tries` sends again)
    /// should be sent again: the error may be one reported for an earlier datagram.
    pub fn send_again(error: &io::Error, tries: u32) -> bool {
        match error.raw_os_error() {
            Some(libc::EINTR) => true,
            // never the answer to this send on a socket that is not connected: a "port
            // unreachable" for an earlier datagram, each try taking one off (a storm of
            // them is bounded by the datagrams sent to dead ports)
            Some(libc::ECONNREFUSED) => tries < 10_000,
            // this datagram's own failure, or an answer reported for an earlier one:
            // a few tries tell them apart
            Some(
                libc::EHOSTUNREACH
                | libc::ENETUNREACH
                | libc::EHOSTDOWN
                | libc::ENETDOWN
                | libc::EMSGSIZE
                | libc::EPROTO,
            ) => tries < 8,
            _ => false,
        }
    }
}

#[cfg(target_os = "linux")]
pub(crate) use linux::{drain, report_errors, send_again, wait};

/// Elsewhere no error is reported for another datagram: only an interrupted send is
/// sent again.
#[cfg(not(target_os = "linux"))]
pub(crate) fn send_again(error: &io::Error, _tries: u32) -> bool {
    error.kind() == io::ErrorKind::Interrupted
}

/// Elsewhere ICMP errors are not reported: unreachable clients expire as before.
#[cfg(not(target_os = "linux"))]
pub(crate) fn report_errors(_socket: &UdpSocket) -> io::Result<()> {
    Ok(())
}

#[cfg(not(target_os = "linux"))]
pub(crate) fn wait(_socket: &UdpSocket, _timeout: Duration) -> Ready {
    // the socket's read timeout does the waiting
    Ready {
        request: true,
        errors: false,
    }
}

#[cfg(not(target_os = "linux"))]
pub(crate) fn drain(_socket: &UdpSocket, _found: impl FnMut(Unreachable)) {}
