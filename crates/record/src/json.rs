//! The JSON of the per-row messages, printed by hand straight into the open chunk: every
//! number of a row is printed once (ryu, the shortest round-trip form `trajectory.csv` prints;
//! itoa for the stamp), then copied into each message that carries it (`x` is in
//! `/wmr/state`, `/wmr/tf` and `/wmr/robot/pose`). Going through serde_json for each message
//! cost more than the whole CSV (`docs/recordings.md`, "Determinism, size and cost").
//!
//! Each number of a row has its own ryu buffer, and all are printed before any is copied: ryu
//! writes its digits in small pieces, and copying them at once (with wider loads) would wait
//! for those stores to complete, which cost more than the copy.
//!
//! The text is what serde_json prints for the structs of [`crate::foxglove`] (the tests compare
//! them): fields in the structs' order, no spaces, `null` for a number that is not finite.

use crate::foxglove::Quaternion;

/// Where a message is printed: a slice of the open chunk as long as the message may be, and
/// how much of it is printed. Writing past its end prints nothing more and marks the message as
/// too long ([`len`](Self::len) is `None`), never a panic.
pub(crate) struct Out<'a> {
    buf: &'a mut [u8],
    pos: usize,
    overflow: bool,
}

impl<'a> Out<'a> {
    /// Print into `buf`.
    pub fn new(buf: &'a mut [u8]) -> Self {
        Self { buf, pos: 0, overflow: false }
    }

    /// The bytes printed; `None` if something did not fit.
    pub fn len(&self) -> Option<usize> {
        (!self.overflow).then_some(self.pos)
    }

    /// The `n` bytes at the end of what is printed, if there is room for them.
    #[inline(always)]
    fn next(&mut self, n: usize) -> Option<&mut [u8]> {
        let slot = self.buf.get_mut(self.pos..self.pos + n);
        self.overflow |= slot.is_none();
        slot
    }

    /// Print `s`.
    #[inline(always)]
    pub fn put(&mut self, s: &[u8]) {
        if let Some(slot) = self.next(s.len()) {
            slot.copy_from_slice(s);
            self.pos += s.len();
        }
    }

    /// Print the first `len` bytes of `bytes`: all `N` are copied (a copy of known size, which
    /// the compiler inlines, where one of the text's length is a call to `memcpy`), then the
    /// end moves back; needs room for `N`.
    #[inline(always)]
    fn put_fixed<const N: usize>(&mut self, bytes: &[u8; N], len: usize) {
        if let Some(slot) = self.next(N) {
            slot.copy_from_slice(bytes);
            self.pos += len.min(N);
        }
    }

    /// Print `s`, a number (at most 32 bytes), as a pair of overlapping pieces of 16 or 8
    /// bytes: copies of known size again.
    #[inline(always)]
    pub fn put_number(&mut self, s: &[u8]) {
        let n = s.len();
        if (16..=32).contains(&n) {
            let (a, b): (&[u8; 16], &[u8; 16]) = (s[..16].try_into().unwrap(), s[n - 16..].try_into().unwrap());
            if let Some(slot) = self.next(n) {
                slot[..16].copy_from_slice(a);
                slot[n - 16..].copy_from_slice(b);
                self.pos += n;
            }
        } else if (8..16).contains(&n) {
            let (a, b): (&[u8; 8], &[u8; 8]) = (s[..8].try_into().unwrap(), s[n - 8..].try_into().unwrap());
            if let Some(slot) = self.next(n) {
                slot[..8].copy_from_slice(a);
                slot[n - 8..].copy_from_slice(b);
                self.pos += n;
            }
        } else {
            self.put(s);
        }
    }
}

impl std::io::Write for Out<'_> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.put(buf);
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// A short text held inline: a key with its punctuation, a stamp.
#[derive(Clone, Copy)]
pub(crate) struct Short<const N: usize> {
    bytes: [u8; N],
    len: usize,
}

impl<const N: usize> Short<N> {
    /// `parts` concatenated; `None` if longer than `N`.
    pub fn new(parts: &[&[u8]]) -> Option<Self> {
        let mut s = Self { bytes: [0; N], len: 0 };
        for p in parts {
            s.bytes.get_mut(s.len..s.len + p.len())?.copy_from_slice(p);
            s.len += p.len();
        }
        Some(s)
    }

    /// Append `part` (if it fits; a stamp always does).
    #[inline]
    fn append(&mut self, part: &[u8]) {
        if let Some(room) = self.bytes.get_mut(self.len..self.len + part.len()) {
            room.copy_from_slice(part);
            self.len += part.len();
        }
    }

    /// Print the text.
    #[inline(always)]
    pub fn print(&self, out: &mut Out) {
        out.put_fixed(&self.bytes, self.len);
    }
}

/// The longest `{"sec":S,"nsec":N}` (S up to 18446744073) is 37 bytes.
pub(crate) type Stamp = Short<40>;

/// Numbers printed besides a row's: the rotation `(z, w)` of the robot.
pub(crate) const EXTRA: usize = 2;

/// Where a row's numbers are printed.
pub(crate) struct RowText {
    values: [ryu::Buffer; 26],
    extra: [ryu::Buffer; EXTRA],
    /// For numbers printed one at a time (the moving obstacles' translations).
    one: ryu::Buffer,
    int: itoa::Buffer,
    /// The whole seconds of the last stamp and `{"sec":S,"nsec":` printed (it changes once a
    /// second of simulated time).
    sec: Option<(u64, Stamp)>,
    /// The last reference heading (its bits) and its rotation `(z, w)` printed: a straight
    /// reference keeps its heading, and its rotation need not be computed and printed again.
    reference: Option<(u64, [Short<24>; 2])>,
}

/// A row's numbers, printed.
pub(crate) struct Printed<'a> {
    /// `Row::values()`, in the order of `wmr_sim::COLUMNS` (`t`, not printed: `null`).
    pub values: [&'a [u8]; 26],
    /// The numbers of [`EXTRA`].
    pub extra: [&'a [u8]; EXTRA],
    /// The rotation `(z, w)` of the reference heading `theta_ref`.
    pub reference: &'a [Short<24>; 2],
    /// `{"sec":S,"nsec":N}`: the log time as a `foxglove.Time`.
    pub stamp: Stamp,
    one: &'a mut ryu::Buffer,
}

/// `x` printed into `buf`, or `null` if it is not finite.
#[inline]
fn number(buf: &mut ryu::Buffer, x: f64) -> &[u8] {
    if x.is_finite() {
        buf.format_finite(x).as_bytes()
    } else {
        b"null"
    }
}

impl RowText {
    pub fn new() -> Self {
        let b = ryu::Buffer::new();
        Self { values: [b; 26], extra: [b; EXTRA], one: b, int: itoa::Buffer::new(), sec: None, reference: None }
    }

    /// Print `values` (a row; `t` is not printed) logged at `ns`, `extra`, and the rotation of
    /// the reference heading `values[8]` (`theta_ref`).
    #[inline(always)]
    pub fn print(&mut self, values: &[f64; 26], extra: [f64; EXTRA], ns: u64) -> Printed<'_> {
        let theta_ref = values[8];
        if self.reference.is_none_or(|(bits, _)| bits != theta_ref.to_bits()) {
            let mut buf = ryu::Buffer::new();
            let q = yaw(theta_ref).map(|c| Short::new(&[number(&mut buf, c)]).expect("ryu prints at most 24 bytes"));
            self.reference = Some((theta_ref.to_bits(), q));
        }
        let mut printed: [&[u8]; 26] = [b"null"; 26];
        for ((p, buf), v) in printed.iter_mut().zip(&mut self.values).zip(values).skip(1) {
            *p = number(buf, *v);
        }
        let mut more: [&[u8]; EXTRA] = [b"null"; EXTRA];
        for ((p, buf), v) in more.iter_mut().zip(&mut self.extra).zip(extra) {
            *p = number(buf, v);
        }
        let sec = ns / 1_000_000_000;
        if self.sec.is_none_or(|(s, _)| s != sec) {
            let text = Stamp::new(&[b"{\"sec\":", self.int.format(sec).as_bytes(), b",\"nsec\":"]);
            self.sec = Some((sec, text.expect("a u64 of seconds fits")));
        }
        let mut stamp = self.sec.expect("set above").1;
        stamp.append(self.int.format(ns % 1_000_000_000).as_bytes());
        stamp.append(b"}");
        let reference = &self.reference.as_ref().expect("set above").1;
        Printed { values: printed, extra: more, reference, stamp, one: &mut self.one }
    }
}

impl Printed<'_> {
    /// Append `x` printed (`null` if it is not finite).
    pub fn push_number(&mut self, buf: &mut Vec<u8>, x: f64) {
        buf.extend_from_slice(number(self.one, x));
    }

    /// The longest message of `fields` numbers and `keys` bytes of text: every number as long
    /// as ryu prints (24 bytes), plus room for the copies of known size at its end.
    pub const fn bound(fields: usize, keys: usize) -> usize {
        keys + fields * 24 + 40
    }
}

/// The `z` and `w` of the rotation by `yaw` (rad) about z ([`Quaternion::yaw`]; `x = y = 0`).
#[inline]
pub(crate) fn yaw(yaw: f64) -> [f64; 2] {
    let q = Quaternion::yaw(yaw);
    [q.z, q.w]
}

/// A planar position `(x, y, 0)` and rotation `(0, 0, z, w)`, printed.
#[derive(Clone, Copy)]
pub(crate) struct Planar<'a> {
    pub x: &'a [u8],
    pub y: &'a [u8],
    pub q: [&'a [u8]; 2],
}

impl<const N: usize> Short<N> {
    /// The text.
    pub fn text(&self) -> &[u8] {
        &self.bytes[..self.len]
    }
}

#[inline(always)]
fn vector_and_rotation(out: &mut Out, vector: &[u8], rotation: &[u8], p: &Planar) {
    out.put(vector);
    out.put(b"{\"x\":");
    out.put_number(p.x);
    out.put(b",\"y\":");
    out.put_number(p.y);
    out.put(b",\"z\":0.0},");
    out.put(rotation);
    out.put(b"{\"x\":0.0,\"y\":0.0,\"z\":");
    out.put_number(p.q[0]);
    out.put(b",\"w\":");
    out.put_number(p.q[1]);
    out.put(b"}");
}

/// The longest `foxglove.FrameTransform` or `foxglove.PoseInFrame` [`frame_transform`] and
/// [`pose_in_frame`] print with frame names of `names` bytes: the text around the numbers is
/// at most 160 bytes, a stamp at most 40 and each of the four numbers 24.
pub(crate) const fn pose_bound(names: usize) -> usize {
    names + Printed::bound(4, 160 + 40)
}

/// Print a `foxglove.FrameTransform` (as `crate::foxglove::FrameTransform` serialises).
/// Inlined, so that constant frame names are copied as constants.
#[inline(always)]
pub(crate) fn frame_transform(out: &mut Out, stamp: &Stamp, parent: &str, child: &str, p: &Planar) {
    out.put(b"{\"timestamp\":");
    stamp.print(out);
    out.put(b",\"parent_frame_id\":\"");
    out.put(parent.as_bytes());
    out.put(b"\",\"child_frame_id\":\"");
    out.put(child.as_bytes());
    out.put(b"\",");
    vector_and_rotation(out, b"\"translation\":", b"\"rotation\":", p);
    out.put(b"}");
}

/// Print a `foxglove.PoseInFrame` (as `crate::foxglove::PoseInFrame` serialises).
#[inline(always)]
pub(crate) fn pose_in_frame(out: &mut Out, stamp: &Stamp, frame: &str, p: &Planar) {
    out.put(b"{\"timestamp\":");
    stamp.print(out);
    out.put(b",\"frame_id\":\"");
    out.put(frame.as_bytes());
    out.put(b"\",\"pose\":{");
    vector_and_rotation(out, b"\"position\":", b"\"orientation\":", p);
    out.put(b"}}");
}

/// How a group topic's message is printed: the keys (with the punctuation before them) and
/// the index of each field's value in the row.
pub(crate) struct GroupFormat {
    fields: Vec<(Key, usize)>,
    /// The longest message.
    pub bound: usize,
}

/// A key with its punctuation: `{"name":` or `,"name":`.
type Key = Short<24>;

impl GroupFormat {
    /// The format of an object with `fields`: (name, index in the row); `None` if a name is
    /// longer than 20 bytes or an index is not one of a row.
    pub fn new<'a>(fields: impl IntoIterator<Item = (&'a str, usize)>) -> Option<Self> {
        let fields: Vec<(Key, usize)> = (fields.into_iter().enumerate())
            .map(|(i, (name, index))| {
                let open: &[u8] = if i == 0 { b"{\"" } else { b",\"" };
                Some((Key::new(&[open, name.as_bytes(), b"\":"])?, (index < 26).then_some(index)?))
            })
            .collect::<Option<_>>()?;
        let bound = Printed::bound(fields.len(), fields.len() * 24 + 2);
        Some(Self { fields, bound })
    }

    /// Print the message of `row` (an empty object for no fields).
    #[inline(always)]
    pub fn write(&self, out: &mut Out, row: &Printed) {
        if self.fields.is_empty() {
            out.put(b"{");
        }
        for (key, index) in &self.fields {
            key.print(out);
            out.put_number(row.values[*index]);
        }
        out.put(b"}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::foxglove::{FrameTransform, Pose, PoseInFrame, Time, Vector3};

    /// The text with every number replaced by `#`, and the numbers (parsed exactly).
    fn split(text: &str) -> (String, Vec<f64>) {
        let (mut skeleton, mut numbers, mut number) = (String::new(), Vec::new(), String::new());
        let mut in_string = false;
        for c in text.chars().chain([' ']) {
            let numeric = !in_string && (c.is_ascii_digit() || "-+.eE".contains(c));
            if numeric {
                number.push(c);
                continue;
            }
            if !number.is_empty() {
                numbers.push(number.parse::<f64>().unwrap());
                number.clear();
                skeleton.push('#');
            }
            in_string ^= c == '"';
            skeleton.push(c);
        }
        (skeleton, numbers)
    }

    /// What `f` prints into room of `bound` bytes (`None`: more than that).
    fn printed(bound: usize, f: impl FnOnce(&mut Out)) -> Option<Vec<u8>> {
        let mut room = vec![0; bound];
        let mut out = Out::new(&mut room);
        f(&mut out);
        let len = out.len()?;
        Some(room[..len].to_vec())
    }

    fn same_json(ours: &[u8], serde: &str) {
        let ours = std::str::from_utf8(ours).unwrap();
        let (a, b) = (split(ours), split(serde));
        assert_eq!(a.0, b.0, "{ours}\n{serde}");
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a.1), bits(&b.1), "{ours}\n{serde}");
    }

    /// The hand-printed messages are what serde_json prints for the structs: the same text
    /// around the numbers, the same numbers to the bit (serde_json's float printer is not ryu
    /// and may choose another, equally exact, notation for some numbers).
    #[test]
    fn messages_are_what_serde_json_prints() {
        let mut r = RowText::new();
        for (ns, x, y, yaw_) in [
            (0, 0.0, 0.0, 0.0),
            (12_345_000_000, 1.5, -2.25, std::f64::consts::FRAC_PI_2),
            (999_999_999, -0.1234567890123, 3.0e-9, -3.0),
            (60_000_000_000, 100.75, 0.1 + 0.2, 10.0),
        ] {
            let mut values = [0.0; 26];
            (values[1], values[2]) = (x, y);
            let [qz, qw] = yaw(yaw_);
            values[8] = yaw_;
            let row = r.print(&values, [qz, qw], ns);
            assert_eq!([row.reference[0].text(), row.reference[1].text()], [row.extra[0], row.extra[1]]);
            let p = Planar { x: row.values[1], y: row.values[2], q: [row.extra[0], row.extra[1]] };
            let timestamp = Time::from_nanos(ns);
            let yaw = yaw_;
            let buf = printed(pose_bound(10), |o| frame_transform(o, &row.stamp, "world", "robot", &p)).unwrap();
            let want = FrameTransform {
                timestamp,
                parent_frame_id: "world",
                child_frame_id: "robot",
                translation: Vector3::new(x, y, 0.0),
                rotation: Quaternion::yaw(yaw),
            };
            same_json(&buf, &serde_json::to_string(&want).unwrap());
            let buf = printed(pose_bound(5), |o| pose_in_frame(o, &row.stamp, "world", &p)).unwrap();
            let want = PoseInFrame { timestamp, frame_id: "world", pose: Pose::planar(x, y, 0.0, yaw) };
            same_json(&buf, &serde_json::to_string(&want).unwrap());
        }
        // a plain case in full
        let mut values = [0.0; 26];
        (values[1], values[2]) = (1.5, -0.25);
        let row = r.print(&values, [0.0, 1.0], 2_000_000_000);
        let p = Planar { x: row.values[1], y: row.values[2], q: [row.extra[0], row.extra[1]] };
        let buf = printed(pose_bound(5), |o| pose_in_frame(o, &row.stamp, "world", &p)).unwrap();
        assert_eq!(
            String::from_utf8(buf).unwrap(),
            r#"{"timestamp":{"sec":2,"nsec":0},"frame_id":"world","pose":{"position":{"x":1.5,"y":-0.25,"z":0.0},"orientation":{"x":0.0,"y":0.0,"z":0.0,"w":1.0}}}"#
        );
    }

    #[test]
    fn groups_print_the_rows_digits_and_null() {
        let mut r = RowText::new();
        let mut values = [0.0; 26];
        values[9] = 0.1 + 0.2;
        values[10] = -1e-300;
        values[20] = f64::INFINITY;
        values[21] = f64::NAN;
        values[0] = 0.5;
        let row = r.print(&values, [0.0; EXTRA], 1);
        let g = GroupFormat::new([("e_x", 9), ("e_y", 10), ("clearance", 20), ("f_v", 21), ("t", 0)]).unwrap();
        let buf = printed(g.bound, |o| g.write(o, &row)).unwrap();
        assert_eq!(
            String::from_utf8(buf).unwrap(),
            r#"{"e_x":0.30000000000000004,"e_y":-1e-300,"clearance":null,"f_v":null,"t":null}"#
        );
        assert_eq!(row.stamp.text(), br#"{"sec":0,"nsec":1}"#);
        let g = GroupFormat::new([]).unwrap();
        assert_eq!(printed(g.bound, |o| g.write(o, &row)).unwrap(), b"{}");
        let mut row = r.print(&values, [f64::NAN, -0.5], u64::MAX);
        assert_eq!(row.stamp.text(), br#"{"sec":18446744073,"nsec":709551615}"#);
        assert_eq!(row.extra[..2], [&b"null"[..], b"-0.5"]);
        let mut buf = b"[".to_vec();
        row.push_number(&mut buf, 2.5);
        row.push_number(&mut buf, f64::NEG_INFINITY);
        assert_eq!(buf, b"[2.5null");
        assert!(GroupFormat::new([("a_name_of_21_letters_", 1)]).is_none());
        assert!(GroupFormat::new([("x", 26)]).is_none());
        // printing a short text cuts the fixed-size copy back to the text
        let stamp = Stamp::new(&[b"1.5", b"null"]).unwrap();
        assert_eq!(printed(64, |o| (o.put(b"ab"), stamp.print(o), o.put(b"!")).0).unwrap(), b"ab1.5null!");
        assert!(Stamp::new(&[&[b'x'; 41]]).is_none());
        // the pieces of a number cover it exactly, whatever its length
        for n in 0..=32 {
            let s: Vec<u8> = (0..n).map(|i| b'a' + i as u8).collect();
            let buf = printed(40, |o| (o.put(b"<"), o.put_number(&s), o.put(b">")).0).unwrap();
            assert_eq!(buf, [&b"<"[..], &s, b">"].concat(), "{n}");
        }
        // what does not fit is not printed, and says so
        let mut room = [0u8; 4];
        let mut out = Out::new(&mut room);
        out.put(b"abc");
        out.put(b"de");
        assert_eq!(out.len(), None);
        assert_eq!(&room[..3], b"abc");
    }

    /// Every message fits its bound with every number as long as ryu prints one.
    #[test]
    fn bounds_hold_for_the_longest_numbers() {
        let longest = -1.2345678901234567e-308;
        let mut r = RowText::new();
        assert_eq!(number(&mut ryu::Buffer::new(), longest).len(), 24);
        let row = r.print(&[longest; 26], [longest; EXTRA], u64::MAX);
        let p = Planar { x: row.values[1], y: row.values[2], q: [row.extra[0], row.extra[1]] };
        let names = "obstacle_65535".len() + "world".len();
        assert!(printed(pose_bound(names), |o| frame_transform(o, &row.stamp, "world", "obstacle_65535", &p)).is_some());
        assert!(printed(pose_bound(5), |o| pose_in_frame(o, &row.stamp, "world", &p)).is_some());
        for g in crate::topics::GROUPS {
            let f =
                GroupFormat::new(g.fields.iter().map(|f| (f.column, crate::topics::column_index(f.column).unwrap())))
                    .unwrap();
            let text = printed(f.bound, |o| f.write(o, &row)).unwrap();
            assert!(text.len() <= f.bound, "{}: {} of {}", g.topic, text.len(), f.bound);
        }
    }
}
