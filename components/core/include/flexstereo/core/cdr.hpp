#pragma once
// Typed samples to and from their serialized CDR form (encapsulation header included), as they travel on
// DDS and as MCAP recordings hold them. decode_cdr validates: a payload that is not a sample of MsgT
// throws, naming `what`.
#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "flexstereo/core/messages.hpp"

namespace flexstereo::core {

template <class MsgT>
MsgT decode_cdr(const uint8_t* cdr, std::size_t size, const std::string& what) {
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<uint32_t>(size));
  if (size) std::memcpy(payload.data, cdr, size);
  payload.length = static_cast<uint32_t>(size);
  typename TypeSupportOf<MsgT>::type ts;
  MsgT msg;
  bool ok = false;
  try {
    ok = ts.deserialize(&payload, &msg);
  } catch (const std::exception&) {  // fastcdr throws NotEnoughMemoryException on short buffers
    ok = false;
  }
  if (!ok) throw std::invalid_argument("not a valid CDR payload of " + what + "'s type");
  return msg;
}

/// Serializes `msg` with `ts` and hands the payload (valid only during the call) to fn(data, size): the
/// one serialization path, without a copy for callers that only pass the bytes on.
template <class MsgT, class Fn>
void with_cdr(const MsgT& msg, typename TypeSupportOf<MsgT>::type& ts, const std::string& what, Fn&& fn) {
  auto* data = const_cast<MsgT*>(&msg);  // Fast DDS 2.x serialize() takes void*; it does not modify
  eprosima::fastrtps::rtps::SerializedPayload_t payload(ts.getSerializedSizeProvider(data)());
  if (!ts.serialize(data, &payload)) throw std::runtime_error("cannot serialize a sample of " + what);
  fn(static_cast<const uint8_t*>(payload.data), static_cast<std::size_t>(payload.length));
}

template <class MsgT>
std::vector<uint8_t> encode_cdr(const MsgT& msg) {
  typename TypeSupportOf<MsgT>::type ts;
  std::vector<uint8_t> out;
  with_cdr(msg, ts, ts.getName(), [&](const uint8_t* d, std::size_t n) { out.assign(d, d + n); });
  return out;
}

}  // namespace flexstereo::core
