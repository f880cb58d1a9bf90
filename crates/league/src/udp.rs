//! UDP sockets for the ecosystem's protocols: multicast groups (SSL-Vision 224.5.23.2:10006,
//! FIRASim 224.0.0.1:10002, VSSRef 224.5.23.2:10003) or plain unicast addresses.
//!
//! Multicast receivers set `SO_REUSEADDR`/`SO_REUSEPORT` so several processes on one machine
//! can listen to one group (two teams watching one simulator); senders pick the multicast interface
//! (`--iface`, default the loopback address, where tests and single-machine set-ups run).

use socket2::{Domain, Protocol, Socket, Type};
use std::io;
use std::net::{Ipv4Addr, SocketAddr, SocketAddrV4, UdpSocket};
use std::time::Duration;

/// The largest datagram any of the protocols sends (the UDP limit).
pub const MAX_DATAGRAM: usize = 65_507;

/// Parses `HOST:PORT` (IPv4), naming the option in the error.
pub fn parse_addr(what: &str, s: &str) -> crate::Result<SocketAddrV4> {
    s.parse::<SocketAddrV4>().map_err(|_| {
        crate::Error::Invalid(format!(
            "{what}: '{s}' is not an IPv4 address with a port (e.g. 224.5.23.2:10006)"
        ))
    })
}

/// A socket that sends to `dest`: for a multicast group, through interface `iface` with
/// loop-back on (so listeners on this machine hear it) and a TTL of 1 (the local network).
pub fn sender(dest: SocketAddrV4, iface: Ipv4Addr) -> io::Result<UdpSocket> {
    let s = Socket::new(Domain::IPV4, Type::DGRAM, Some(Protocol::UDP))?;
    if dest.ip().is_multicast() {
        s.set_multicast_if_v4(&iface)?;
        s.set_multicast_loop_v4(true)?;
        s.set_multicast_ttl_v4(1)?;
        s.bind(&SocketAddr::from((Ipv4Addr::UNSPECIFIED, 0)).into())?;
    } else {
        let local = if dest.ip().is_loopback() {
            Ipv4Addr::LOCALHOST
        } else {
            Ipv4Addr::UNSPECIFIED
        };
        s.bind(&SocketAddr::from((local, 0)).into())?;
    }
    let s: UdpSocket = s.into();
    s.connect(dest)?;
    Ok(s)
}

/// A socket that receives what is sent to `addr`: joins the group on `iface` for a multicast
/// address, binds the address itself otherwise. Reads time out after `timeout`.
pub fn receiver(addr: SocketAddrV4, iface: Ipv4Addr, timeout: Duration) -> io::Result<UdpSocket> {
    let s = Socket::new(Domain::IPV4, Type::DGRAM, Some(Protocol::UDP))?;
    if addr.ip().is_multicast() {
        // Several listeners of one group on one machine (two teams watching one simulator).
        // Not for unicast: a second process there would silently take half the datagrams.
        s.set_reuse_address(true)?;
        #[cfg(all(unix, not(target_os = "solaris"), not(target_os = "illumos")))]
        s.set_reuse_port(true)?;
        s.bind(&SocketAddr::from((Ipv4Addr::UNSPECIFIED, addr.port())).into())?;
        s.join_multicast_v4(addr.ip(), &iface)?;
    } else {
        s.bind(&SocketAddr::V4(addr).into())?;
    }
    let s: UdpSocket = s.into();
    s.set_read_timeout(Some(timeout.max(Duration::from_millis(1))))?;
    Ok(s)
}

/// Receives one datagram, `None` on a time-out (or nothing waiting on a non-blocking socket).
pub fn recv(sock: &UdpSocket, buf: &mut [u8]) -> io::Result<Option<(usize, SocketAddr)>> {
    match sock.recv_from(buf) {
        Ok(x) => Ok(Some(x)),
        Err(e)
            if matches!(
                e.kind(),
                io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
            ) =>
        {
            Ok(None)
        }
        // A previous send to a closed port is reported here on some systems: not fatal.
        Err(e) if e.kind() == io::ErrorKind::ConnectionRefused => Ok(None),
        Err(e) => Err(e),
    }
}

/// Sends one datagram on a connected socket. A unicast receiver that was not listening for an
/// earlier datagram makes the kernel report "connection refused" on the next send, dropping
/// it; that report is stale, so the send is retried once.
pub fn send(sock: &UdpSocket, bytes: &[u8]) -> io::Result<()> {
    match sock.send(bytes) {
        Ok(_) => Ok(()),
        Err(e) if e.kind() == io::ErrorKind::ConnectionRefused => match sock.send(bytes) {
            Ok(_) => Ok(()),
            Err(e) => Err(e),
        },
        Err(e) => Err(e),
    }
}
