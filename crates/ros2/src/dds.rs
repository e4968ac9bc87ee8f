//! DDS plumbing shared by both nodes: the participant (optionally restricted to some
//! networks), QoS as stated on the command line, topics, and the watch over discovery that
//! reports a QoS the peer cannot match and a type name that differs from ours.

use std::collections::{HashMap, HashSet};
use std::fmt;
use std::net::IpAddr;
use std::str::FromStr;

use anyhow::{anyhow, Context as _, Result};
use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::{Context, MessageTypeName, Name, Node, NodeName, NodeOptions, QosProfile};
use rustdds::{
    DomainParticipantBuilder, DomainParticipantStatusEvent, DomainParticipantStatusListener, StatusEvented, GUID,
};

/// A topic's QoS as given on the command line: `reliable[:DEPTH]` or `best-effort[:DEPTH]`
/// (keep-last `DEPTH`, volatile).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct QosSpec {
    /// Reliable (lost samples are resent) or best effort.
    pub reliable: bool,
    /// Keep-last depth, samples.
    pub depth: usize,
}

impl QosSpec {
    /// Reliable, keep last `depth`.
    pub const fn reliable(depth: usize) -> Self {
        QosSpec { reliable: true, depth }
    }

    /// Best effort, keep last `depth`.
    pub const fn best_effort(depth: usize) -> Self {
        QosSpec { reliable: false, depth }
    }

    /// The ros2-client profile.
    pub fn profile(&self) -> QosProfile {
        let p = QosProfile::subscription_default();
        let p = if self.reliable { p.reliability_reliable(WhenFull::DEFAULT) } else { p.reliability_best_effort() };
        p.durability(Durability::Volatile).history(History::KeepLast { depth: self.depth })
    }
}

impl fmt::Display for QosSpec {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "{}:{}", if self.reliable { "reliable" } else { "best-effort" }, self.depth)
    }
}

impl FromStr for QosSpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (kind, depth) = s.split_once(':').unwrap_or((s, "10"));
        let reliable = match kind {
            "reliable" => true,
            "best-effort" | "best_effort" => false,
            _ => return Err(format!("`{kind}`: the reliability is `reliable` or `best-effort`")),
        };
        let depth: usize = depth.parse().map_err(|_| format!("`{depth}`: the depth is a whole number of samples"))?;
        if depth == 0 {
            return Err("the depth is at least 1".into());
        }
        Ok(QosSpec { reliable, depth })
    }
}

/// A parsed ROS 2 topic name (`/odom`, `wheel_effort_controller/commands`).
pub fn topic_name(s: &str) -> Result<Name> {
    let full = if s.starts_with('/') { s.to_string() } else { format!("/{s}") };
    Name::parse(&full).map_err(|e| anyhow!("`{s}` is not a ROS 2 topic name: {e:?}"))
}

/// The DDS topic name of a ROS 2 topic (`/odom` → `rt/odom`).
pub fn dds_topic(s: &str) -> String {
    format!("rt/{}", s.trim_start_matches('/'))
}

/// The DDS type name of a message (`nav_msgs::msg::dds_::Odometry_`).
pub fn dds_type(package: &str, name: &str) -> String {
    MessageTypeName::new(package, name).dds_msg_type()
}

/// One node on its own participant, and the watch over discovery.
pub struct Net {
    /// The ros2-client node.
    pub node: Node,
    status: DomainParticipantStatusListener,
    /// Our endpoints: GUID → (ROS topic, DDS type name).
    ours: HashMap<GUID, (String, String)>,
    /// ROS topic → DDS type name, for the type check.
    types: HashMap<String, String>,
    /// Our endpoints that matched a remote one.
    matched: HashSet<GUID>,
    /// Remote endpoints already reported.
    reported: HashSet<GUID>,
    /// QoS mismatches seen.
    pub qos_mismatches: u64,
    /// Type-name mismatches seen.
    pub type_mismatches: u64,
}

impl Net {
    /// A node named `name` on DDS domain `domain`; with `networks`, DDS uses only the
    /// interfaces with those addresses (e.g. `127.0.0.1`: loopback only).
    pub fn open(name: &str, domain: u16, networks: &[IpAddr]) -> Result<Net> {
        let mut b = DomainParticipantBuilder::new(domain);
        if !networks.is_empty() {
            b = b.with_only_networks(networks.iter().copied());
        }
        let participant = b.build().map_err(|e| anyhow!("cannot start DDS on domain {domain}: {e:?}"))?;
        let status = participant.status_listener();
        let context = Context::from_domain_participant(participant).map_err(|e| anyhow!("ROS 2 context: {e:?}"))?;
        let node = context
            .new_node(NodeName::new("/", name).map_err(|e| anyhow!("node name `{name}`: {e:?}"))?, NodeOptions::new())
            .map_err(|e| anyhow!("cannot create node `{name}`: {e:?}"))?;
        Ok(Net {
            node,
            status,
            ours: HashMap::new(),
            types: HashMap::new(),
            matched: HashSet::new(),
            reported: HashSet::new(),
            qos_mismatches: 0,
            type_mismatches: 0,
        })
    }

    /// A publisher of `(package, type)` messages on the ROS topic `topic`.
    pub fn publisher<M: serde::Serialize>(
        &mut self,
        topic: &str,
        ty: (&str, &str),
        qos: QosSpec,
    ) -> Result<ros2_client::Publisher<M>> {
        let t = self
            .node
            .create_topic(&topic_name(topic)?, MessageTypeName::new(ty.0, ty.1), &qos.profile())
            .map_err(|e| anyhow!("topic {topic}: {e:?}"))?;
        let p = self.node.create_publisher(&t, None).map_err(|e| anyhow!("publisher on {topic}: {e:?}"))?;
        self.remember(p.guid(), topic, ty);
        Ok(p)
    }

    /// A subscription to `(package, type)` messages on the ROS topic `topic`.
    pub fn subscription<M: 'static>(
        &mut self,
        topic: &str,
        ty: (&str, &str),
        qos: QosSpec,
    ) -> Result<ros2_client::Subscription<M>> {
        let t = self
            .node
            .create_topic(&topic_name(topic)?, MessageTypeName::new(ty.0, ty.1), &qos.profile())
            .map_err(|e| anyhow!("topic {topic}: {e:?}"))?;
        let s = self.node.create_subscription(&t, None).map_err(|e| anyhow!("subscription to {topic}: {e:?}"))?;
        self.remember(s.guid(), topic, ty);
        Ok(s)
    }

    fn remember(&mut self, guid: GUID, topic: &str, ty: (&str, &str)) {
        let topic = format!("/{}", topic.trim_start_matches('/'));
        self.ours.insert(guid, (topic.clone(), dds_type(ty.0, ty.1)));
        self.types.insert(dds_topic(&topic), dds_type(ty.0, ty.1));
    }

    /// True once the endpoint `guid` of ours has matched a remote one.
    pub fn is_matched(&self, guid: GUID) -> bool {
        self.matched.contains(&guid)
    }

    /// Read what discovery said since the last call: note matches, and return one line per
    /// problem (a QoS the peer cannot match; a different type name on one of our topics).
    pub fn poll_events(&mut self) -> Vec<String> {
        let mut out = Vec::new();
        while let Some(e) = self.status.try_recv_status() {
            match e {
                DomainParticipantStatusEvent::RemoteReaderMatched { local_writer, .. } => {
                    self.matched.insert(local_writer);
                }
                DomainParticipantStatusEvent::RemoteWriterMatched { local_reader, .. } => {
                    self.matched.insert(local_reader);
                }
                DomainParticipantStatusEvent::RemoteReaderQosIncompatible {
                    local_writer,
                    remote_reader,
                    requested_qos,
                    offered_qos,
                } if self.reported.insert(remote_reader) => {
                    self.qos_mismatches += 1;
                    let topic = self.ours.get(&local_writer).map_or("?", |(t, _)| t.as_str());
                    out.push(format!(
                            "QoS mismatch on {topic}: a remote reader requests what we do not offer ({} incompatible; we offer {}, it requests {})",
                            offered_qos.compliance_failure_wrt(&requested_qos).map_or("?".into(), |p| format!("{p:?}")),
                            describe(&offered_qos),
                            describe(&requested_qos)
                        ));
                }
                DomainParticipantStatusEvent::RemoteWriterQosIncompatible {
                    local_reader,
                    remote_writer,
                    requested_qos,
                    offered_qos,
                } if self.reported.insert(remote_writer) => {
                    self.qos_mismatches += 1;
                    let topic = self.ours.get(&local_reader).map_or("?", |(t, _)| t.as_str());
                    out.push(format!(
                            "QoS mismatch on {topic}: a remote writer offers less than we request ({} incompatible; it offers {}, we request {})",
                            offered_qos.compliance_failure_wrt(&requested_qos).map_or("?".into(), |p| format!("{p:?}")),
                            describe(&offered_qos),
                            describe(&requested_qos)
                        ));
                }
                DomainParticipantStatusEvent::ReaderDetected { reader: d }
                | DomainParticipantStatusEvent::WriterDetected { writer: d } => {
                    if let Some(ours) = self.types.get(&d.topic_name) {
                        if *ours != d.type_name && self.reported.insert(d.guid) {
                            self.type_mismatches += 1;
                            out.push(format!(
                                "type mismatch on DDS topic {}: a remote endpoint uses type {}, we use {ours} (nothing will be delivered)",
                                d.topic_name, d.type_name
                            ));
                        }
                    }
                }
                _ => {}
            }
        }
        out
    }
}

/// `reliable keep-last 10`-style description of a QoS as announced in discovery.
fn describe(q: &rustdds::QosPolicies) -> String {
    use rustdds::policy::{History as H, Reliability as R};
    let r = match q.reliability() {
        Some(R::Reliable { .. }) => "reliable",
        Some(R::BestEffort) => "best-effort",
        None => "default reliability",
    };
    let h = match q.history() {
        Some(H::KeepLast { depth }) => format!("keep-last {depth}"),
        Some(H::KeepAll) => "keep-all".into(),
        None => "default history".into(),
    };
    let d = match q.durability() {
        Some(d) => format!("{d:?}").to_lowercase(),
        None => "volatile".into(),
    };
    format!("{r} {h} {d}")
}

/// The addresses of `--network` arguments.
pub fn parse_networks(list: &[String]) -> Result<Vec<IpAddr>> {
    list.iter().map(|s| s.parse().with_context(|| format!("`{s}` is not an IP address"))).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn qos_specs_parse_and_print() {
        assert_eq!("reliable:100".parse::<QosSpec>(), Ok(QosSpec::reliable(100)));
        assert_eq!("best-effort".parse::<QosSpec>(), Ok(QosSpec::best_effort(10)));
        assert_eq!(QosSpec::best_effort(5).to_string(), "best-effort:5");
        assert!("sometimes:3".parse::<QosSpec>().unwrap_err().contains("reliable"));
        assert!("reliable:x".parse::<QosSpec>().is_err());
        assert!("reliable:0".parse::<QosSpec>().is_err());
        let p = QosSpec::reliable(7).profile();
        assert_eq!(p.history, History::KeepLast { depth: 7 });
    }

    #[test]
    fn names_as_ros_2_puts_them_on_dds() {
        assert_eq!(dds_topic("/odom"), "rt/odom");
        assert_eq!(dds_topic("wheel_effort_controller/commands"), "rt/wheel_effort_controller/commands");
        assert_eq!(dds_type("nav_msgs", "Odometry"), "nav_msgs::msg::dds_::Odometry_");
        assert!(topic_name("/wheel_effort_controller/commands").is_ok());
        assert!(topic_name("/bad topic").is_err());
    }
}
