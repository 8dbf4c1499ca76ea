//! The protobuf wire of `graspd.v1`, with the status codes of the errors a client causes:
//!
//! - a message that does not decode as its protobuf type is INVALID_ARGUMENT (tonic's codec
//!   says INTERNAL, gRPC's table for a server that cannot parse a request; here bad input is
//!   the client's to fix, as in [`crate::service::ErrorKind`]'s table), with the message type
//!   named ([`Codec`], the codec of the generated server and client, see `build.rs`);
//! - a message over the server's size limit is RESOURCE_EXHAUSTED (tonic says OUT_OF_RANGE),
//!   gRPC's own code for it, with both sizes and `graspd-error-kind: message_too_large`
//!   ([`SizeLimitStatus`], around the generated server: tonic checks the size before any codec
//!   sees the message; an upload's chunks through `status::from_client_stream`).

use bytes::Buf;
use futures::future::BoxFuture;
use std::marker::PhantomData;
use std::task::{Context, Poll};
use tonic::codec::{BufferSettings, DecodeBuf, Decoder};
use tonic::{Code, Status};
use tonic_prost::{ProstCodec, ProstDecoder, ProstEncoder};

/// prost's codec, with decode errors as INVALID_ARGUMENT naming the message type.
#[derive(Debug, Clone, Copy)]
pub struct Codec<T, U>(PhantomData<(T, U)>);

impl<T, U> Default for Codec<T, U> {
    fn default() -> Self {
        Self(PhantomData)
    }
}

impl<T, U> tonic::codec::Codec for Codec<T, U>
where
    T: prost::Message + Send + 'static,
    U: prost::Message + Default + Send + 'static,
{
    type Encode = T;
    type Decode = U;
    type Encoder = ProstEncoder<T>;
    type Decoder = MessageDecoder<U>;

    fn encoder(&mut self) -> Self::Encoder {
        ProstCodec::<T, U>::default().encoder()
    }

    fn decoder(&mut self) -> Self::Decoder {
        MessageDecoder(ProstCodec::<T, U>::default().decoder())
    }
}

/// prost's decoder, its errors given the code INVALID_ARGUMENT.
#[derive(Debug)]
pub struct MessageDecoder<U>(ProstDecoder<U>);

impl<U: prost::Message + Default> Decoder for MessageDecoder<U> {
    type Item = U;
    type Error = Status;

    fn decode(&mut self, buf: &mut DecodeBuf<'_>) -> Result<Option<U>, Status> {
        let bytes = buf.remaining();
        self.0.decode(buf).map_err(|e| {
            let name = std::any::type_name::<U>()
                .rsplit("::")
                .next()
                .unwrap_or("request");
            Status::invalid_argument(format!(
                "the {bytes}-byte message is not a valid {name} protobuf message: {}",
                e.message()
            ))
        })
    }

    fn buffer_settings(&self) -> BufferSettings {
        self.0.buffer_settings()
    }
}

/// The sizes in tonic's message-size error (`found N bytes, the limit is: M bytes`).
pub fn size_limit_of(status: &Status) -> Option<(u64, u64)> {
    if status.code() != Code::OutOfRange {
        return None;
    }
    let m = status.message();
    let rest = m.strip_prefix("Error, decoded message length too large: found ")?;
    let (found, rest) = rest.split_once(" bytes, the limit is: ")?;
    let limit = rest.strip_suffix(" bytes")?;
    Some((found.parse().ok()?, limit.parse().ok()?))
}

/// A gRPC service whose size-limit answers (tonic's OUT_OF_RANGE, in the response headers:
/// the request is refused before the handler runs) become
/// [`ServiceError::MessageTooLarge`](crate::service::ServiceError::MessageTooLarge)
/// (RESOURCE_EXHAUSTED, with graspd's error metadata).
#[derive(Debug, Clone)]
pub struct SizeLimitStatus<S>(pub S);

impl<S: tonic::server::NamedService> tonic::server::NamedService for SizeLimitStatus<S> {
    const NAME: &'static str = S::NAME;
}

impl<S, B, R> tower::Service<axum::http::Request<B>> for SizeLimitStatus<S>
where
    S: tower::Service<axum::http::Request<B>, Response = axum::http::Response<R>>,
    S::Future: Send + 'static,
{
    type Response = axum::http::Response<R>;
    type Error = S::Error;
    type Future = BoxFuture<'static, Result<Self::Response, Self::Error>>;

    fn poll_ready(&mut self, cx: &mut Context<'_>) -> Poll<Result<(), Self::Error>> {
        self.0.poll_ready(cx)
    }

    fn call(&mut self, req: axum::http::Request<B>) -> Self::Future {
        let fut = self.0.call(req);
        Box::pin(async move {
            let mut res = fut.await?;
            let sizes = Status::from_header_map(res.headers()).and_then(|s| size_limit_of(&s));
            if let Some((found, limit)) = sizes {
                // Replaces grpc-status and grpc-message (and drops any details), and adds
                // graspd-error-kind.
                let status =
                    Status::from(crate::service::ServiceError::MessageTooLarge { found, limit });
                res.headers_mut().remove("grpc-status-details-bin");
                let _ = status.add_header(res.headers_mut());
                for (k, v) in status.metadata().clone().into_headers().iter() {
                    res.headers_mut().insert(k.clone(), v.clone());
                }
            }
            Ok(res)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tonic_size_errors_are_read() {
        let s = Status::out_of_range(
            "Error, decoded message length too large: found 5000000 bytes, the limit is: 4194304 bytes",
        );
        assert_eq!(size_limit_of(&s), Some((5_000_000, 4_194_304)));
        assert_eq!(size_limit_of(&Status::out_of_range("other")), None);
        assert_eq!(size_limit_of(&Status::internal(s.message())), None);
    }
}
