//! The ROS 1 wire format: little endian, unaligned, strings and sequences prefixed by a u32 length.
//!
//! A bag's (or a converted MCAP's) message data is the bare serialised message: unlike the TCPROS
//! stream, it carries no 4-byte total-length prefix. `serde_rosmsg` 0.2 (2017, on `error-chain`
//! 0.10) expects that prefix, and is unmaintained, so this module has its own small serde
//! deserializer. Every length read from the payload is checked against the bytes that remain
//! before anything is allocated, and a sequence that claims more elements than there are bytes
//! left fails at once: every element of every type decoded here is at least one byte, so such a
//! length cannot be right.
//!
//! Its serializer, which only the tests and the test kit use, is [`super::ros1_encode`].

use std::fmt;

use serde::de::{self, DeserializeSeed, SeqAccess, Visitor};

use super::{DecodeError, Endian, ReadHeader1, Wire};

/// The ROS 1 wire format, for [`super::reduce`].
pub(super) struct Ros1;

impl Wire for Ros1 {
    type Header = ReadHeader1;
    type Order = byteorder::LittleEndian;
    const ENDIAN: Endian = Endian::Little;
    const ALIGNED: bool = false;

    fn read_prefix<'a, T: de::Deserialize<'a>>(body: &'a [u8]) -> Result<(T, usize), DecodeError> {
        from_prefix(body).map_err(|e| DecodeError::Truncated(e.to_string()))
    }
}

/// Reads a `T` from the start of `data`, with the bytes it took; bytes after it are ignored, as
/// the CDR reader does.
fn from_prefix<'de, T: de::Deserialize<'de>>(data: &'de [u8]) -> Result<(T, usize), Error> {
    let mut de = Deserializer { input: data, total: data.len() };
    let value = T::deserialize(&mut de)?;
    Ok((value, de.at()))
}

/// Reads a `T` from the start of `data`; bytes after it are ignored.
#[cfg(test)]
fn from_bytes<'de, T: de::Deserialize<'de>>(data: &'de [u8]) -> Result<T, Error> {
    from_prefix(data).map(|(value, _)| value)
}

/// Why a ROS 1 payload could not be read or written.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub(super) enum Error {
    /// The payload ends before the field does.
    #[error("{needed} byte(s) needed at byte {at} of {total}")]
    Eof {
        /// Bytes the field needs.
        needed: usize,
        /// Offset of the field.
        at: usize,
        /// Payload length.
        total: usize,
    },
    /// A string or sequence length points past the end of the payload.
    #[error("length {claimed} at byte {at} exceeds the {left} byte(s) left")]
    Length {
        /// The length read.
        claimed: u32,
        /// Offset of the length.
        at: usize,
        /// Bytes after it.
        left: usize,
    },
    /// A Rust type the ROS 1 format has no representation for.
    #[error("{0} has no ROS 1 representation")]
    Unsupported(&'static str),
    /// A message from serde (a struct with too few fields, say).
    #[error("{0}")]
    Custom(String),
}

impl de::Error for Error {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        Self::Custom(msg.to_string())
    }
}

struct Deserializer<'de> {
    input: &'de [u8],
    total: usize,
}

impl<'de> Deserializer<'de> {
    fn at(&self) -> usize {
        self.total - self.input.len()
    }

    fn take(&mut self, n: usize) -> Result<&'de [u8], Error> {
        if n > self.input.len() {
            return Err(Error::Eof { needed: n, at: self.at(), total: self.total });
        }
        let (head, rest) = self.input.split_at(n);
        self.input = rest;
        Ok(head)
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N], Error> {
        let bytes = self.take(N)?;
        let mut out = [0u8; N];
        out.copy_from_slice(bytes);
        Ok(out)
    }

    /// A u32 length prefix, checked against the bytes after it (each element is at least one).
    fn length(&mut self) -> Result<usize, Error> {
        let at = self.at();
        let claimed = u32::from_le_bytes(self.array()?);
        let left = self.input.len();
        if claimed as usize > left {
            return Err(Error::Length { claimed, at, left });
        }
        Ok(claimed as usize)
    }
}

macro_rules! number {
    ($method:ident, $visit:ident, $ty:ty) => {
        fn $method<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Error> {
            visitor.$visit(<$ty>::from_le_bytes(self.array()?))
        }
    };
}

impl<'de> de::Deserializer<'de> for &mut Deserializer<'de> {
    type Error = Error;

    fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Error> {
        Err(Error::Unsupported("a self-describing value"))
    }

    fn deserialize_bool<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Error> {
        visitor.visit_bool(self.array::<1>()?[0] != 0)
    }

    number!(deserialize_i8, visit_i8, i8);
    number!(deserialize_i16, visit_i16, i16);
    number!(deserialize_i32, visit_i32, i32);
    number!(deserialize_i64, visit_i64, i64);
    number!(deserialize_u8, visit_u8, u8);
    number!(deserialize_u16, visit_u16, u16);
    number!(deserialize_u32, visit_u32, u32);
    number!(deserialize_u64, visit_u64, u64);
    number!(deserialize_f32, visit_f32, f32);
    number!(deserialize_f64, visit_f64, f64);

    fn deserialize_char<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Error> {
        Err(Error::Unsupported("char"))
    }

    fn deserialize_str<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Error> {
        let n = self.length()?;
        let bytes = self.take(n)?;
        // ROS 1 does not promise UTF-8; a garbled frame id should not cost the whole message.
        match std::str::from_utf8(bytes) {
            Ok(s) => visitor.visit_borrowed_str(s),
            Err(_) => visitor.visit_string(String::from_utf8_lossy(bytes).into_owned()),
        }
    }

    fn deserialize_string<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Error> {
        self.deserialize_str(visitor)
    }

    fn deserialize_bytes<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Error> {
        let n = self.length()?;
        visitor.visit_borrowed_bytes(self.take(n)?)
    }

    fn deserialize_byte_buf<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Error> {
        self.deserialize_bytes(visitor)
    }

    fn deserialize_option<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Error> {
        Err(Error::Unsupported("Option"))
    }

    fn deserialize_unit<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Error> {
        visitor.visit_unit()
    }

    fn deserialize_unit_struct<V: Visitor<'de>>(
        self,
        _: &'static str,
        visitor: V,
    ) -> Result<V::Value, Error> {
        visitor.visit_unit()
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        _: &'static str,
        visitor: V,
    ) -> Result<V::Value, Error> {
        visitor.visit_newtype_struct(self)
    }

    fn deserialize_seq<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Error> {
        let len = self.length()?;
        visitor.visit_seq(Elements { de: self, left: len })
    }

    fn deserialize_tuple<V: Visitor<'de>>(self, len: usize, visitor: V) -> Result<V::Value, Error> {
        // Fixed-size arrays (`float64[36]`) have no length prefix.
        visitor.visit_seq(Elements { de: self, left: len })
    }

    fn deserialize_tuple_struct<V: Visitor<'de>>(
        self,
        _: &'static str,
        len: usize,
        visitor: V,
    ) -> Result<V::Value, Error> {
        self.deserialize_tuple(len, visitor)
    }

    fn deserialize_map<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Error> {
        Err(Error::Unsupported("a map"))
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _: &'static str,
        fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, Error> {
        self.deserialize_tuple(fields.len(), visitor)
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _: &'static str,
        _: &'static [&'static str],
        _: V,
    ) -> Result<V::Value, Error> {
        Err(Error::Unsupported("an enum"))
    }

    fn deserialize_identifier<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Error> {
        Err(Error::Unsupported("a field name"))
    }

    fn deserialize_ignored_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Error> {
        Err(Error::Unsupported("a skipped value"))
    }

    fn is_human_readable(&self) -> bool {
        false
    }
}

struct Elements<'a, 'de> {
    de: &'a mut Deserializer<'de>,
    left: usize,
}

impl<'de> SeqAccess<'de> for Elements<'_, 'de> {
    type Error = Error;

    fn next_element_seed<T: DeserializeSeed<'de>>(&mut self, seed: T) -> Result<Option<T::Value>, Error> {
        if self.left == 0 {
            return Ok(None);
        }
        self.left -= 1;
        seed.deserialize(&mut *self.de).map(Some)
    }

    fn size_hint(&self) -> Option<usize> {
        // Never more than the bytes left, whatever the prefix said; serde caps it further.
        Some(self.left.min(self.de.input.len()))
    }
}

#[cfg(test)]
mod tests {
    use super::super::{
        Decoded, Encoding, Header1, Imu, LaserScan, Odometry, PoseStamped, PoseWithCovarianceStamped,
        Quaternion, RosType, Vector3,
    };
    use super::*;

    fn decode(ty: RosType, data: &[u8]) -> Result<Decoded, DecodeError> {
        super::super::decode(ty, Encoding::Ros1, data)
    }

    fn header() -> Header1 {
        Header1 { seq: 7, secs: 3, nsecs: 5, frame_id: "odom".into() }
    }

    fn bytes<T: serde::Serialize>(m: &T) -> Vec<u8> {
        super::super::ros1_encode::encode(m).expect("plain message structs serialise")
    }

    fn scan() -> LaserScan<Header1> {
        LaserScan {
            header: header(),
            angle_min: -1.0,
            angle_max: 1.0,
            angle_increment: 0.5,
            time_increment: 0.001,
            scan_time: 0.1,
            range_min: 0.1,
            range_max: 20.0,
            ranges: vec![1.0, f32::INFINITY, 3.0, f32::NAN, 5.0],
            intensities: vec![9.0; 5],
        }
    }

    /// One encoded sample of each type, with what it must decode to.
    fn samples() -> Vec<(RosType, Vec<u8>)> {
        let mut odom =
            Odometry { header: header(), child_frame_id: "base_link".into(), ..Default::default() };
        odom.pose.pose.position = Vector3 { x: 1.5, y: -2.0, z: 0.3 };
        odom.pose.pose.orientation = Quaternion::from_yaw(0.7);
        odom.pose.covariance[5][5] = 0.25;
        let mut imu = Imu { header: header(), ..Default::default() };
        imu.linear_acceleration.z = 9.81;
        let mut goal = PoseStamped { header: header(), ..Default::default() };
        goal.pose.position = Vector3 { x: 4.0, y: 5.0, z: 0.0 };
        let mut amcl = PoseWithCovarianceStamped { header: header(), ..Default::default() };
        amcl.pose.pose.position = Vector3 { x: -1.0, y: 2.0, z: 0.0 };
        amcl.pose.pose.orientation = Quaternion::from_yaw(-2.0);
        vec![
            (RosType::Odometry, bytes(&odom)),
            (RosType::Imu, bytes(&imu)),
            (RosType::LaserScan, bytes(&scan())),
            (RosType::PoseStamped, bytes(&goal)),
            (RosType::PoseWithCovarianceStamped, bytes(&amcl)),
        ]
    }

    #[test]
    fn the_layout_is_little_endian_unaligned_with_u32_length_prefixes() {
        // Written out by hand from the ROS 1 serialisation spec, not by the serializer.
        let expected: Vec<u8> =
            [&7u32.to_le_bytes()[..], &3u32.to_le_bytes(), &5u32.to_le_bytes(), &4u32.to_le_bytes(), b"odom"]
                .concat();
        assert_eq!(bytes(&header()), expected);
        let back: Header1 = from_bytes(&expected).unwrap();
        assert_eq!((back.seq, back.secs, back.nsecs, back.frame_id.as_str()), (7, 3, 5, "odom"));
        // Odometry: header, child_frame_id, then 7 + 36 + 6 + 36 doubles with no prefix or padding.
        let (_, odom) = &samples()[0];
        assert_eq!(odom.len(), expected.len() + 4 + 9 + 8 * (7 + 36 + 6 + 36));
    }

    #[test]
    fn every_type_round_trips() {
        let decoded: Vec<Decoded> = samples().iter().map(|(ty, b)| decode(*ty, b).unwrap()).collect();
        let Decoded::Odometry(p) = &decoded[0] else { panic!("{:?}", decoded[0]) };
        assert_eq!((p.x, p.y), (1.5, -2.0));
        assert!((p.yaw - 0.7).abs() < 1e-12);
        assert_eq!(decoded[1], Decoded::Imu { accel_z_m_per_s2: 9.81 });
        let Decoded::Scan(s) = &decoded[2] else { panic!("{:?}", decoded[2]) };
        assert_eq!((s.angle_min, s.angle_increment, s.range_min, s.range_max), (-1.0, 0.5, 0.1, 20.0));
        assert_eq!(s.ranges.len(), 5);
        assert!(s.ranges[1].is_infinite() && s.ranges[3].is_nan());
        let Decoded::Pose(g) = &decoded[3] else { panic!("{:?}", decoded[3]) };
        assert_eq!((g.x, g.y, g.yaw), (4.0, 5.0, 0.0));
        let Decoded::Pose(a) = &decoded[4] else { panic!("{:?}", decoded[4]) };
        assert_eq!((a.x, a.y), (-1.0, 2.0));
        assert!((a.yaw + 2.0).abs() < 1e-12);
        // The whole structure comes back, not only what the engine keeps.
        let full: LaserScan<Header1> = from_bytes(&samples()[2].1).unwrap();
        assert_eq!(full.header.frame_id, "odom");
        assert_eq!(full.intensities, vec![9.0; 5]);
        assert_eq!((full.time_increment, full.scan_time), (0.001, 0.1));
    }

    #[test]
    fn every_truncation_of_every_type_is_an_error() {
        for (ty, b) in samples() {
            for cut in 0..b.len() {
                assert!(decode(ty, &b[..cut]).is_err(), "{ty:?} cut at {cut} of {}", b.len());
            }
            assert!(decode(ty, &b).is_ok());
        }
    }

    #[test]
    fn a_scan_claiming_four_billion_ranges_fails_at_the_length() {
        let mut b = bytes(&scan());
        // ranges' prefix follows the header (12 + 4 + 4 bytes) and 7 floats.
        let at = 12 + 4 + 4 + 7 * 4;
        assert_eq!(&b[at..at + 4], &5u32.to_le_bytes());
        b[at..at + 4].copy_from_slice(&u32::MAX.to_le_bytes());
        let err = from_bytes::<LaserScan<Header1>>(&b).unwrap_err();
        // Refused where the length was read: nothing sized by it was allocated or iterated.
        assert!(matches!(err, Error::Length { claimed: u32::MAX, at: 48, .. }), "{err}");
        assert!(decode(RosType::LaserScan, &b).is_err());
        // A string length past the end is refused the same way.
        let mut b = bytes(&scan());
        b[12..16].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(matches!(from_bytes::<Header1>(&b), Err(Error::Length { at: 12, .. })));
    }

    #[test]
    fn a_non_utf8_frame_id_does_not_lose_the_message() {
        let mut imu = Imu { header: header(), ..Default::default() };
        imu.linear_acceleration.z = 1.0;
        let mut b = bytes(&imu);
        b[16] = 0xff; // first byte of "odom"
        assert_eq!(decode(RosType::Imu, &b), Ok(Decoded::Imu { accel_z_m_per_s2: 1.0 }));
    }

    #[test]
    fn a_nan_goal_is_refused() {
        let mut goal = PoseStamped { header: header(), ..Default::default() };
        goal.pose.position.y = f64::NAN;
        assert_eq!(decode(RosType::PoseStamped, &bytes(&goal)), Err(DecodeError::NonFinite("pose")));
    }
}
