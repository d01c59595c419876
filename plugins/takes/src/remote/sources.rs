//! Which sources' packets the remote trigger takes: [`AllowedSources`] (one network,
//! the user's `ADDR[/PREFIX]`), [`SourceFilter`] (the networks taken, by default this
//! host's own, see [`SourceFilter::default_for`]) and the interfaces they are read from.

use std::fmt;
use std::net::{IpAddr, Ipv4Addr, Ipv6Addr, SocketAddr};
use std::str::FromStr;

/// The sources whose packets are taken: an address and a prefix length
/// (`192.168.1.0/24`, `10.0.0.7/32`, `fe80::/64`). An IPv4 source arriving on a
/// dual-stack socket (`::ffff:a.b.c.d`) is taken as the IPv4 address it is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AllowedSources {
    network: IpAddr,
    prefix: u8,
}

impl AllowedSources {
    /// `address/prefix`, its host bits cleared; the prefix at most the address's bits.
    pub fn new(address: IpAddr, prefix: u8) -> Result<Self, String> {
        let address = address.to_canonical();
        let bits = match address {
            IpAddr::V4(_) => 32,
            IpAddr::V6(_) => 128,
        };
        if prefix > bits {
            return Err(format!(
                "/{prefix} is longer than the {bits} bits of {address}"
            ));
        }
        let network = match address {
            IpAddr::V4(a) => IpAddr::V4(Ipv4Addr::from(u32::from(a) & mask32(prefix))),
            IpAddr::V6(a) => IpAddr::V6(Ipv6Addr::from(u128::from(a) & mask128(prefix))),
        };
        Ok(AllowedSources { network, prefix })
    }

    /// This one host.
    pub fn host(address: IpAddr) -> Self {
        let address = address.to_canonical();
        let prefix = if address.is_ipv4() { 32 } else { 128 };
        AllowedSources {
            network: address,
            prefix,
        }
    }

    /// Loopback only: 127.0.0.0/8 and ::1 (an IPv4 loopback source on a dual-stack
    /// socket is IPv4).
    pub fn loopback() -> Self {
        AllowedSources {
            network: IpAddr::V4(Ipv4Addr::new(127, 0, 0, 0)),
            prefix: 8,
        }
    }

    /// The network's address (host bits clear) and prefix length.
    pub fn network(&self) -> (IpAddr, u8) {
        (self.network, self.prefix)
    }

    /// Whether a packet from `source` is taken.
    pub fn contains(&self, source: IpAddr) -> bool {
        let source = source.to_canonical();
        // the default's loopback takes ::1 too
        if *self == AllowedSources::loopback() && source == IpAddr::V6(Ipv6Addr::LOCALHOST) {
            return true;
        }
        match (self.network, source) {
            (IpAddr::V4(net), IpAddr::V4(ip)) => {
                u32::from(ip) & mask32(self.prefix) == u32::from(net)
            }
            (IpAddr::V6(net), IpAddr::V6(ip)) => {
                u128::from(ip) & mask128(self.prefix) == u128::from(net)
            }
            _ => false,
        }
    }
}

/// The prefix length of a netmask (`255.255.252.0` is 22): its leading one bits, none
/// when they are not contiguous (`255.0.255.0`).
pub fn prefix_of_netmask(netmask: IpAddr) -> Option<u8> {
    let (ones, contiguous) = match netmask {
        IpAddr::V4(mask) => {
            let bits = u32::from(mask);
            let ones = bits.leading_ones();
            (ones, bits == mask32(ones as u8))
        }
        IpAddr::V6(mask) => {
            let bits = u128::from(mask);
            let ones = bits.leading_ones();
            (ones, bits == mask128(ones as u8))
        }
    };
    contiguous.then_some(ones as u8)
}

/// One address of a local network interface, with its netmask.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct InterfaceAddress {
    pub address: IpAddr,
    pub netmask: IpAddr,
}

impl InterfaceAddress {
    /// The interface's subnet: the address with its netmask's prefix; the address alone
    /// when the netmask is of another family, not contiguous, or `/0` (not a subnet).
    pub fn subnet(&self) -> AllowedSources {
        let address = self.address.to_canonical();
        let prefix = match (address, self.netmask) {
            (IpAddr::V4(_), IpAddr::V4(_)) | (IpAddr::V6(_), IpAddr::V6(_)) => {
                prefix_of_netmask(self.netmask).filter(|p| *p > 0)
            }
            _ => None,
        };
        prefix.map_or(AllowedSources::host(address), |prefix| {
            AllowedSources::new(address, prefix).expect("a netmask's prefix fits its address")
        })
    }
}

/// This host's interface addresses and netmasks (`getifaddrs`).
#[cfg(any(target_os = "linux", target_os = "android"))]
pub fn local_interfaces() -> std::io::Result<Vec<InterfaceAddress>> {
    let mut list: *mut libc::ifaddrs = std::ptr::null_mut();
    // SAFETY: getifaddrs writes a list it allocated to `list` when it returns 0.
    if unsafe { libc::getifaddrs(&mut list) } != 0 {
        return Err(std::io::Error::last_os_error());
    }
    let mut interfaces = Vec::new();
    let mut at = list;
    while !at.is_null() {
        // SAFETY: `at` is a node of the list getifaddrs made, freed only below.
        let entry = unsafe { &*at };
        // SAFETY: each is null or points at a sockaddr of the family it names, whole
        // (Linux stores a full sockaddr_in / sockaddr_in6, netmasks included).
        let (address, netmask) = unsafe { (ip_of(entry.ifa_addr), ip_of(entry.ifa_netmask)) };
        if let (Some(address), Some(netmask)) = (address, netmask) {
            interfaces.push(InterfaceAddress { address, netmask });
        }
        at = entry.ifa_next;
    }
    // SAFETY: the list getifaddrs made, not used after this.
    unsafe { libc::freeifaddrs(list) };
    Ok(interfaces)
}

/// Elsewhere the netmasks' layout differs: not read.
#[cfg(not(any(target_os = "linux", target_os = "android")))]
pub fn local_interfaces() -> std::io::Result<Vec<InterfaceAddress>> {
    Err(std::io::Error::new(
        std::io::ErrorKind::Unsupported,
        "reading the network interfaces is supported on Linux only",
    ))
}

/// The IP address of an IPv4 or IPv6 `sockaddr`; none for a null one or another family.
///
/// # Safety
/// `addr` is null or points at a whole sockaddr of the family it names.
#[cfg(any(target_os = "linux", target_os = "android"))]
unsafe fn ip_of(addr: *const libc::sockaddr) -> Option<IpAddr> {
    if addr.is_null() {
        return None;
    }
    // SAFETY: as the caller promises; the family says which struct it is.
    unsafe {
        match i32::from((*addr).sa_family) {
            libc::AF_INET => {
                let v4 = &*addr.cast::<libc::sockaddr_in>();
                Some(IpAddr::V4(Ipv4Addr::from(u32::from_be(v4.sin_addr.s_addr))))
            }
            libc::AF_INET6 => {
                let v6 = &*addr.cast::<libc::sockaddr_in6>();
                Some(IpAddr::V6(Ipv6Addr::from(v6.sin6_addr.s6_addr)))
            }
            _ => None,
        }
    }
}

/// The sources a listener takes packets from: one or more networks, a packet from any
/// of them taken. The user's choice is one [`AllowedSources`]; the default is
/// [`SourceFilter::default_for`] the address bound.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SourceFilter {
    networks: Vec<AllowedSources>,
}

impl From<AllowedSources> for SourceFilter {
    fn from(allowed: AllowedSources) -> Self {
        SourceFilter {
            networks: vec![allowed],
        }
    }
}

impl SourceFilter {
    /// The default for a listener bound to `bind`, from this host's interfaces as they
    /// are now (see the module's documentation).
    pub fn default_for(bind: SocketAddr) -> Self {
        let interfaces = local_interfaces().unwrap_or_default();
        SourceFilter::default_among(bind, &interfaces)
    }

    /// The default for `bind` on a host with these interface addresses: bound to every
    /// address, loopback and every interface's subnet; bound to one, loopback and the
    /// subnet of its interface (the address alone if no interface has it).
    pub fn default_among(bind: SocketAddr, interfaces: &[InterfaceAddress]) -> Self {
        let bind = bind.ip().to_canonical();
        let mut networks = vec![
            AllowedSources::loopback(),
            AllowedSources::host(IpAddr::V6(Ipv6Addr::LOCALHOST)),
        ];
        let mut add = |network: AllowedSources| {
            if !networks.contains(&network) {
                networks.push(network);
            }
        };
        if bind.is_unspecified() {
            interfaces.iter().for_each(|i| add(i.subnet()));
        } else {
            let mut own = interfaces
                .iter()
                .filter(|i| i.address.to_canonical() == bind)
                .peekable();
            if own.peek().is_none() {
                add(AllowedSources::host(bind));
            }
            own.for_each(|i| add(i.subnet()));
        }
        SourceFilter { networks }
    }

    pub fn networks(&self) -> &[AllowedSources] {
        &self.networks
    }

    /// Whether a packet from `source` is taken: it is in one of the networks.
    pub fn contains(&self, source: IpAddr) -> bool {
        self.networks.iter().any(|n| n.contains(source))
    }
}

impl fmt::Display for SourceFilter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (k, network) in self.networks.iter().enumerate() {
            if k > 0 {
                f.write_str(", ")?;
            }
            write!(f, "{network}")?;
        }
        Ok(())
    }
}

fn mask32(prefix: u8) -> u32 {
    u32::MAX.checked_shl(32 - u32::from(prefix)).unwrap_or(0)
}

fn mask128(prefix: u8) -> u128 {
    u128::MAX.checked_shl(128 - u32::from(prefix)).unwrap_or(0)
}

impl fmt::Display for AllowedSources {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.network, self.prefix)
    }
}

impl FromStr for AllowedSources {
    type Err = String;

    /// `ADDR` (that host) or `ADDR/PREFIX`.
    fn from_str(text: &str) -> Result<Self, String> {
        let text = text.trim();
        let (address, prefix) = match text.split_once('/') {
            Some((address, prefix)) => (address, Some(prefix)),
            None => (text, None),
        };
        let address: IpAddr = address
            .trim()
            .parse()
            .map_err(|_| format!("`{text}` is not an IP address or ADDRESS/PREFIX"))?;
        match prefix {
            None => Ok(AllowedSources::host(address)),
            Some(prefix) => {
                let prefix = prefix.trim().parse::<u8>().map_err(|_| {
                    format!("`{text}`: the prefix `{prefix}` is not a number of bits")
                })?;
                AllowedSources::new(address, prefix).map_err(|e| format!("`{text}`: {e}"))
            }
        }
    }
}

impl serde::Serialize for AllowedSources {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_str(self)
    }
}

impl<'de> serde::Deserialize<'de> for AllowedSources {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let text = String::deserialize(deserializer)?;
        text.parse().map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn allowed_sources_parse_and_match() {
        let ip = |s: &str| s.parse::<IpAddr>().unwrap();
        let net: AllowedSources = "192.168.1.77/24".parse().unwrap();
        assert_eq!(net.to_string(), "192.168.1.0/24");
        assert!(net.contains(ip("192.168.1.5")));
        assert!(
            net.contains(ip("::ffff:192.168.1.200")),
            "IPv4 on a dual-stack socket"
        );
        assert!(!net.contains(ip("192.168.2.5")));
        let host: AllowedSources = "127.0.0.1".parse().unwrap();
        assert_eq!(host.to_string(), "127.0.0.1/32");
        assert!(host.contains(ip("127.0.0.1")) && !host.contains(ip("127.0.0.2")));
        let everyone: AllowedSources = "0.0.0.0/0".parse().unwrap();
        assert!(everyone.contains(ip("8.8.8.8")) && !everyone.contains(ip("::2")));
        let v6: AllowedSources = "fe80::1:2/64".parse().unwrap();
        assert_eq!(v6.to_string(), "fe80::/64");
        assert!(v6.contains(ip("fe80::9")) && !v6.contains(ip("fe81::9")));
        for bad in [
            "",
            "host",
            "10.0.0.1/33",
            "::1/129",
            "10.0.0.1/x",
            "10.0.0/8",
        ] {
            let error = bad.parse::<AllowedSources>().unwrap_err();
            assert!(error.contains(&format!("`{}`", bad.trim())), "{error}");
        }
    }

    #[test]
    fn netmasks_are_prefix_lengths() {
        let prefix = |mask: &str| prefix_of_netmask(mask.parse().unwrap());
        assert_eq!(prefix("255.255.255.0"), Some(24));
        assert_eq!(prefix("255.255.252.0"), Some(22));
        assert_eq!(prefix("255.0.0.0"), Some(8));
        assert_eq!(prefix("255.255.255.255"), Some(32));
        assert_eq!(prefix("0.0.0.0"), Some(0));
        assert_eq!(prefix("255.0.255.0"), None, "not contiguous");
        assert_eq!(prefix("ffff:ffff:ffff:ffff::"), Some(64));
        assert_eq!(prefix("ffff:ffff:ffff:fff0::"), Some(60));
        assert_eq!(prefix("ffff:ffff:ffff:ffff:ffff:ffff:ffff:ffff"), Some(128));
        assert_eq!(prefix("ffff::ffff"), None);
        let subnet = |address: &str, netmask: &str| {
            InterfaceAddress {
                address: address.parse().unwrap(),
                netmask: netmask.parse().unwrap(),
            }
            .subnet()
            .to_string()
        };
        assert_eq!(subnet("192.168.1.20", "255.255.252.0"), "192.168.0.0/22");
        assert_eq!(subnet("10.1.2.3", "255.255.255.255"), "10.1.2.3/32");
        assert_eq!(
            subnet("fe80::fc:ff:fe00:1", "ffff:ffff:ffff:ffff::"),
            "fe80::/64"
        );
        // not a subnet: the address alone
        assert_eq!(subnet("10.1.2.3", "0.0.0.0"), "10.1.2.3/32");
        assert_eq!(subnet("10.1.2.3", "255.0.255.0"), "10.1.2.3/32");
        assert_eq!(subnet("10.1.2.3", "ffff::"), "10.1.2.3/32");
    }

    #[test]
    fn the_default_is_the_hosts_own_addresses_and_subnets() {
        let interface = |address: &str, netmask: &str| InterfaceAddress {
            address: address.parse().unwrap(),
            netmask: netmask.parse().unwrap(),
        };
        let host = [
            interface("127.0.0.1", "255.0.0.0"),
            interface("::1", "ffff:ffff:ffff:ffff:ffff:ffff:ffff:ffff"),
            interface("192.168.1.20", "255.255.252.0"),
            interface("10.5.0.9", "255.255.0.0"),
            interface("fe80::1", "ffff:ffff:ffff:ffff::"),
        ];
        let default =
            |bind: &str| SourceFilter::default_among(bind.parse().unwrap(), &host).to_string();
        let everything = "127.0.0.0/8, ::1/128, 192.168.0.0/22, 10.5.0.0/16, fe80::/64";
        assert_eq!(default("0.0.0.0:30000"), everything);
        assert_eq!(default("[::]:30000"), everything);
        assert_eq!(
            default("192.168.1.20:30000"),
            "127.0.0.0/8, ::1/128, 192.168.0.0/22"
        );
        assert_eq!(
            default("[::ffff:10.5.0.9]:30000"),
            "127.0.0.0/8, ::1/128, 10.5.0.0/16"
        );
        assert_eq!(default("127.0.0.1:30000"), "127.0.0.0/8, ::1/128");
        // an address no interface has (the interfaces unread): itself and loopback
        assert_eq!(
            default("10.9.9.9:30000"),
            "127.0.0.0/8, ::1/128, 10.9.9.9/32"
        );
        let ip = |s: &str| s.parse::<IpAddr>().unwrap();
        let all = SourceFilter::default_among("0.0.0.0:1".parse().unwrap(), &host);
        for source in [
            "127.0.0.1",
            "::1",
            "::ffff:127.0.0.1",
            "192.168.3.254",
            "::ffff:192.168.0.1",
            "10.5.200.1",
            "fe80::99",
        ] {
            assert!(all.contains(ip(source)), "{source}");
        }
        for source in ["192.168.4.1", "10.6.0.1", "203.0.113.7", "fe81::1", "::2"] {
            assert!(!all.contains(ip(source)), "{source}");
        }
        let one = SourceFilter::default_among("192.168.1.20:1".parse().unwrap(), &host);
        assert!(one.contains(ip("192.168.2.7")) && one.contains(ip("127.0.0.1")));
        assert!(!one.contains(ip("10.5.0.1")), "another interface's subnet");
        let loopback = AllowedSources::loopback();
        for source in ["127.0.0.1", "127.9.9.9", "::1", "::ffff:127.0.0.1"] {
            assert!(loopback.contains(source.parse().unwrap()), "{source}");
        }
        assert!(!loopback.contains("10.0.0.1".parse().unwrap()));
    }
}
