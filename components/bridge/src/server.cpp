// Server: the locks checked, then the protocol state (sessions.hpp) behind its transport (transport.hpp).
#include "flexstereo/bridge/server.hpp"

#include "auth.hpp"
#include "protocol.hpp"
#include "sessions.hpp"
#include "transport.hpp"

namespace flexstereo::bridge {

struct Server::Impl {
  std::unique_ptr<Sessions> sessions;
  std::unique_ptr<Transport> transport;  // destroyed first: no io thread is left using the sessions
};

Server::Server(ServerOptions options) : impl_(std::make_unique<Impl>()) {
  check_locks(options);
  auto tls = options.tls.enabled() ? make_tls_context(options.tls) : nullptr;
  impl_->sessions = std::make_unique<Sessions>(std::move(options));
  impl_->transport = make_transport(*impl_->sessions, std::move(tls));
}

Server::~Server() { impl_->transport.reset(); }

uint16_t Server::port() const { return impl_->transport->port(); }
uint32_t Server::add_channel(const ChannelInfo& info) { return impl_->sessions->add_channel(info); }
void Server::remove_channel(uint32_t channel_id) { impl_->sessions->remove_channel(channel_id); }
void Server::publish(uint32_t channel_id, uint64_t timestamp_ns, const uint8_t* data, std::size_t size) {
  impl_->sessions->publish(channel_id, timestamp_ns, data, size);
}
void Server::broadcast_status(int level, const std::string& message) { impl_->sessions->broadcast_status(level, message); }
void Server::broadcast_time(uint64_t timestamp_ns) { impl_->sessions->broadcast_time(timestamp_ns); }
std::size_t Server::subscribers(uint32_t channel_id) const { return impl_->sessions->subscribers(channel_id); }
std::vector<ClientStats> Server::clients() const { return impl_->sessions->clients(); }
uint32_t Server::add_service(const ServiceInfo& info) { return impl_->sessions->add_service(info); }
void Server::remove_service(uint32_t service_id) { impl_->sessions->remove_service(service_id); }
void Server::respond(const ServiceCall& call, const uint8_t* data, std::size_t size) {
  impl_->sessions->answer(call, protocol::service_call_response(call, data, size), true);
}
void Server::fail(const ServiceCall& call, const std::string& message) {
  impl_->sessions->answer(call, protocol::service_call_failure(call.service_id, call.call_id, message), false);
}
void Server::parameter_values(const ParameterRequest& request, const std::string& parameters_json) {
  impl_->sessions->parameter_values(request, parameters_json);
}
ParameterSubscriptions Server::parameter_subscriptions() const { return impl_->sessions->parameter_subscriptions(); }
void Server::parameter_updates(const std::string& parameters_json) { impl_->sessions->parameter_updates(parameters_json); }
void Server::client_status(uint64_t client, int level, const std::string& message) {
  impl_->sessions->client_status(client, level, message);
}
void Server::set_connection_graph(const ConnectionGraph& graph) { impl_->sessions->set_connection_graph(graph); }

}  // namespace flexstereo::bridge
