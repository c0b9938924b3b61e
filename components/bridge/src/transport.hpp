#pragma once
// The sockets: websocketpp over Boost.Asio (ws://, or wss:// with a TLS context) and the one io thread
// that does all socket work. It authenticates clients during the handshake and hands their frames to
// Sessions; Sessions reaches each connection through a Link whose sends are posted to the io thread.
#include <boost/asio/ssl/context.hpp>

#include <cstdint>
#include <memory>

#include "sessions.hpp"

namespace flexstereo::bridge {

class Transport {
 public:
  virtual ~Transport() = default;  // closes every connection (with a grace), joins the io thread
  virtual uint16_t port() const = 0;
};

/// Binds and starts the io thread (throws std::runtime_error naming address:port if it cannot listen).
/// `tls` null: ws://. `sessions` must outlive the transport.
std::unique_ptr<Transport> make_transport(Sessions& sessions, std::shared_ptr<boost::asio::ssl::context> tls);

}  // namespace flexstereo::bridge
