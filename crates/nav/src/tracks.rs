//! Moving things in consecutive scans: small clusters of returns followed from scan to scan,
//! with a velocity estimate (the safety layer's barrier counts an obstacle's velocity, and the
//! local map forgets a mover's old returns sooner).
//!
//! A scan's returns are cut into clusters where consecutive beams' hit points are more than
//! `gap` apart (or a beam returns nothing). A cluster no wider than `max_size` (a person, a cart,
//! a post) is a candidate; wider ones (walls) are not tracked. Each candidate is matched to the
//! nearest track whose predicted centroid is within `gate` (plus `max_speed` times the time
//! since), greedily by distance; its velocity is the low-passed difference of centroids over
//! time. A track is *moving* once it has been matched `confirm` times in a row and its speed
//! exceeds `min_speed`; a track not matched for `forget` seconds is dropped.
//!
//! A cluster's centroid moves a little as the viewpoint moves even for a static post (the visible
//! arc slides over its surface); `min_speed` and the confirmation keep that out. Fixed capacity:
//! at most [`MAX_TRACKS`] tracks and [`MAX_CLUSTERS`] clusters per scan.

use wmr_core::Vec2;

use crate::math::hypot;

/// Most tracks followed at once.
pub const MAX_TRACKS: usize = 32;
/// Most clusters kept from one scan (the nearest).
pub const MAX_CLUSTERS: usize = 64;

/// How clusters are cut and followed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackParams {
    /// Consecutive hit points farther apart than this start a new cluster, m.
    pub gap: f64,
    /// Clusters wider than this are not tracked, m.
    pub max_size: f64,
    /// The fastest motion followed, m/s.
    pub max_speed: f64,
    /// The matching distance beyond the predicted motion, m.
    pub gate: f64,
    /// Below this speed a track counts as static, m/s.
    pub min_speed: f64,
    /// Matches in a row before a track counts as moving.
    pub confirm: u32,
    /// A track not seen for this long is dropped, s.
    pub forget: f64,
    /// The low-pass time constant of the velocity, s.
    pub smoothing: f64,
}

impl Default for TrackParams {
    fn default() -> Self {
        Self {
            gap: 0.15,
            max_size: 0.8,
            max_speed: 2.0,
            gate: 0.15,
            min_speed: 0.25,
            confirm: 3,
            forget: 0.5,
            smoothing: 0.15,
        }
    }
}

/// One followed cluster.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Track {
    /// Centroid at the last match, m.
    pub centroid: Vec2,
    /// Half the cluster's extent at the last match, m.
    pub radius: f64,
    /// Velocity estimate, m/s.
    pub velocity: Vec2,
    /// Time of the last match, s.
    pub seen: f64,
    /// Time the track was started, s.
    pub born: f64,
    /// Matches in a row.
    pub hits: u32,
}

impl Track {
    /// True once confirmed and faster than `min_speed`.
    pub fn moving(&self, p: &TrackParams) -> bool {
        self.hits >= p.confirm && hypot(self.velocity[0], self.velocity[1]) >= p.min_speed
    }
}

/// One cluster of a scan: its centroid, its extent, and the beams it spans.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Cluster {
    /// Mean of its hit points, m.
    pub centroid: Vec2,
    /// Half its extent (the distance between its end points), m.
    pub radius: f64,
    /// First and one-past-last beam.
    pub beams: (u32, u32),
    /// The track it was matched to, if any.
    pub track: Option<u8>,
}

/// The tracker: parameters, tracks, and the last scan's clusters.
#[derive(Clone, Debug)]
pub struct Tracker {
    params: TrackParams,
    tracks: [Option<Track>; MAX_TRACKS],
    clusters: [Cluster; MAX_CLUSTERS],
    n_clusters: usize,
}

impl Tracker {
    /// A tracker with no tracks.
    pub fn new(params: TrackParams) -> Self {
        Self { params, tracks: [None; MAX_TRACKS], clusters: [Cluster::default(); MAX_CLUSTERS], n_clusters: 0 }
    }

    /// The parameters.
    pub fn params(&self) -> &TrackParams {
        &self.params
    }

    /// The tracks followed now.
    pub fn tracks(&self) -> impl Iterator<Item = &Track> {
        self.tracks.iter().flatten()
    }

    /// The last scan's trackable clusters.
    pub fn clusters(&self) -> &[Cluster] {
        &self.clusters[..self.n_clusters]
    }

    /// The index (into [`clusters`](Self::clusters)) of the cluster a beam's return belongs to.
    pub fn cluster_of(&self, beam: usize) -> Option<usize> {
        let b = beam as u32;
        self.clusters().iter().position(|c| c.beams.0 <= b && b < c.beams.1)
    }

    /// The moving track cluster `ci` was matched to, if it was matched to a moving one.
    pub fn moving_track_of_cluster(&self, ci: usize) -> Option<&Track> {
        let c = self.clusters().get(ci)?;
        c.track.and_then(|i| self.tracks[i as usize].as_ref()).filter(|t| t.moving(&self.params))
    }

    /// Cut the scan's world-frame hit points (`None` for a beam without a return) into clusters
    /// and follow them; `t` is the scan's time (s), `origin` the sensor's position (m).
    pub fn update(&mut self, t: f64, origin: Vec2, hits: impl Iterator<Item = Option<Vec2>>) {
        let p = self.params;
        self.n_clusters = 0;
        // the clusters: runs of hit points each within `gap` of the previous
        let mut run: Option<(u32, Vec2, Vec2, Vec2, u32)> = None; // (first beam, first, last, sum, count)
        let close = |run: &mut Option<(u32, Vec2, Vec2, Vec2, u32)>, end: u32, out: &mut Self| {
            if let Some((b0, first, last, sum, n)) = run.take() {
                let size = hypot(last[0] - first[0], last[1] - first[1]);
                if size <= p.max_size {
                    let c = Cluster {
                        centroid: [sum[0] / n as f64, sum[1] / n as f64],
                        radius: 0.5 * size,
                        beams: (b0, end),
                        track: None,
                    };
                    out.keep(c, origin);
                }
            }
        };
        let mut beam = 0u32;
        for h in hits {
            match (h, &mut run) {
                (Some(q), Some((_, _, last, sum, n))) if hypot(q[0] - last[0], q[1] - last[1]) <= p.gap => {
                    *last = q;
                    sum[0] += q[0];
                    sum[1] += q[1];
                    *n += 1;
                }
                (Some(q), _) => {
                    close(&mut run, beam, self);
                    run = Some((beam, q, q, q, 1));
                }
                (None, _) => close(&mut run, beam, self),
            }
            beam += 1;
        }
        close(&mut run, beam, self);
        // drop what was not seen for `forget`
        for slot in self.tracks.iter_mut() {
            if slot.is_some_and(|tr| t - tr.seen > p.forget) {
                *slot = None;
            }
        }
        // greedy matching, nearest pairs first
        let mut used = [false; MAX_TRACKS];
        loop {
            let mut best: Option<(f64, usize, usize)> = None;
            for (ci, c) in self.clusters[..self.n_clusters].iter().enumerate() {
                if c.track.is_some() {
                    continue;
                }
                for (ti, tr) in self.tracks.iter().enumerate() {
                    let Some(tr) = tr else { continue };
                    if used[ti] {
                        continue;
                    }
                    let dt = (t - tr.seen).max(0.0);
                    let pred = [tr.centroid[0] + tr.velocity[0] * dt, tr.centroid[1] + tr.velocity[1] * dt];
                    let d = hypot(c.centroid[0] - pred[0], c.centroid[1] - pred[1]);
                    if d <= p.gate + p.max_speed * dt && best.is_none_or(|b| d < b.0) {
                        best = Some((d, ci, ti));
                    }
                }
            }
            let Some((_, ci, ti)) = best else { break };
            used[ti] = true;
            self.clusters[ci].track = Some(ti as u8);
            let c = self.clusters[ci];
            let tr = self.tracks[ti].as_mut().expect("matched to a live track");
            let dt = t - tr.seen;
            if dt > 0.0 {
                let v = [(c.centroid[0] - tr.centroid[0]) / dt, (c.centroid[1] - tr.centroid[1]) / dt];
                let a = if tr.hits == 0 { 1.0 } else { dt / (p.smoothing + dt) };
                tr.velocity =
                    [tr.velocity[0] + a * (v[0] - tr.velocity[0]), tr.velocity[1] + a * (v[1] - tr.velocity[1])];
                tr.hits += 1;
            }
            tr.centroid = c.centroid;
            tr.radius = c.radius;
            tr.seen = t;
        }
        // new tracks for the clusters left over
        for ci in 0..self.n_clusters {
            if self.clusters[ci].track.is_some() {
                continue;
            }
            if let Some(ti) = self.tracks.iter().position(Option::is_none) {
                let c = self.clusters[ci];
                self.tracks[ti] = Some(Track {
                    centroid: c.centroid,
                    radius: c.radius,
                    velocity: [0.0; 2],
                    seen: t,
                    born: t,
                    hits: 0,
                });
                self.clusters[ci].track = Some(ti as u8);
            }
        }
    }

    /// Keep a cluster, the nearest [`MAX_CLUSTERS`] to `origin` when there are more.
    fn keep(&mut self, c: Cluster, origin: Vec2) {
        let d = |c: &Cluster| hypot(c.centroid[0] - origin[0], c.centroid[1] - origin[1]);
        if self.n_clusters < MAX_CLUSTERS {
            self.clusters[self.n_clusters] = c;
            self.n_clusters += 1;
        } else if let Some((i, far)) =
            self.clusters.iter().enumerate().max_by(|a, b| d(a.1).total_cmp(&d(b.1))).map(|(i, f)| (i, d(f)))
        {
            if d(&c) < far {
                self.clusters[i] = c;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The hit points of a scan from the origin against discs `(centre, radius)` (beams every
    /// 0.5 degrees over 270).
    fn hits(discs: &[(Vec2, f64)]) -> impl Iterator<Item = Option<Vec2>> + '_ {
        (0..540).map(move |i| {
            let a = -2.356 + 4.712 * i as f64 / 539.0;
            let d = [libm::cos(a), libm::sin(a)];
            let mut best = f64::INFINITY;
            for &(c, r) in discs {
                let b = -(c[0] * d[0] + c[1] * d[1]);
                let q = c[0] * c[0] + c[1] * c[1] - r * r;
                let disc = b * b - q;
                if disc >= 0.0 && -b - libm::sqrt(disc) > 0.0 {
                    best = best.min(-b - libm::sqrt(disc));
                }
            }
            best.is_finite().then(|| [best * d[0], best * d[1]])
        })
    }

    #[test]
    fn a_walking_person_gets_its_velocity_and_a_post_stays_static() {
        let mut tr = Tracker::new(TrackParams::default());
        for k in 0..20 {
            let t = 0.05 * k as f64;
            // a person (r = 0.25) crossing at 1 m/s, 3 m ahead; a post (r = 0.075) at (2, -1)
            let person = ([3.0, -1.5 + 1.0 * t], 0.25);
            let post = ([2.0, -1.0], 0.075);
            tr.update(t, [0.0, 0.0], hits(&[person, post]));
        }
        let moving: Vec<&Track> = tr.tracks().filter(|t| t.moving(tr.params())).collect();
        assert_eq!(moving.len(), 1, "{:?}", tr.tracks().collect::<Vec<_>>());
        let v = moving[0].velocity;
        assert!((v[0]).abs() < 0.1 && (v[1] - 1.0).abs() < 0.1, "{v:?}");
        // the post's track exists and is static
        assert!(tr.tracks().any(|t| !t.moving(tr.params()) && hypot(t.centroid[0] - 2.0, t.centroid[1] + 1.0) < 0.1));
    }
}
