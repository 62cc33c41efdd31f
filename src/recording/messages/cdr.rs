//! OMG CDR as ROS 2 writes it: a 4-byte encapsulation header naming the byte order, then the
//! message with every primitive aligned to its size from the start of the body.
//!
//! The structs are read by the [`cdr_encoding`] deserializer, which checks every length against
//! the bytes that remain before it allocates; [`Cdr`] puts it behind [`Wire`] for
//! [`super::reduce`].

use std::marker::PhantomData;

use serde::{Deserialize, Serialize};

use super::{DecodeError, Endian, ReadHeader2, Wire};

/// The byte order a CDR payload's encapsulation header names.
pub(super) enum Order {
    /// `CDR_BE` (representation 0x0000).
    Big,
    /// `CDR_LE` (representation 0x0001), what ROS 2 writes on every common machine.
    Little,
}

/// Splits a CDR payload into the byte order its encapsulation header names and the body after
/// the header (to which the body's alignment is relative).
pub(super) fn split(data: &[u8]) -> Result<(Order, &[u8]), DecodeError> {
    let Some((header, body)) = data.split_first_chunk::<4>() else {
        return Err(DecodeError::Truncated("no CDR encapsulation header".into()));
    };
    match u16::from_be_bytes([header[0], header[1]]) {
        0x0000 => Ok((Order::Big, body)),
        0x0001 => Ok((Order::Little, body)),
        other => Err(DecodeError::Representation(other)),
    }
}

/// CDR in byte order `BO`, for [`super::reduce`].
pub(super) struct Cdr<BO>(PhantomData<BO>);

/// The two byte orders a CDR payload may be in, each with its [`Endian`].
pub(super) trait CdrOrder: byteorder::ByteOrder {
    /// The order as a value.
    const ENDIAN: Endian;
}

impl CdrOrder for byteorder::BigEndian {
    const ENDIAN: Endian = Endian::Big;
}

impl CdrOrder for byteorder::LittleEndian {
    const ENDIAN: Endian = Endian::Little;
}

impl<BO: CdrOrder> Wire for Cdr<BO> {
    type Header = ReadHeader2;
    type Order = BO;
    const ENDIAN: Endian = BO::ENDIAN;
    const ALIGNED: bool = true;

    fn read_prefix<'a, T: Deserialize<'a>>(body: &'a [u8]) -> Result<(T, usize), DecodeError> {
        cdr_encoding::from_bytes::<T, BO>(body).map_err(|e| DecodeError::Truncated(e.to_string()))
    }
}

/// Serialises a message as CDR in byte `order`, with its encapsulation header.
pub(super) fn encode<T: Serialize>(message: &T, order: Order) -> Vec<u8> {
    // Serialising plain structs of numbers, strings and vectors into a Vec cannot fail.
    let (representation, body) = match order {
        Order::Big => (0x00, cdr_encoding::to_vec::<T, byteorder::BigEndian>(message)),
        Order::Little => (0x01, cdr_encoding::to_vec::<T, byteorder::LittleEndian>(message)),
    };
    let mut out = vec![0x00, representation, 0x00, 0x00];
    out.extend_from_slice(&body.unwrap_or_default());
    out
}
