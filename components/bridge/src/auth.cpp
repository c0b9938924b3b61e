#include "auth.hpp"

#include <algorithm>
#include <fstream>
#include <stdexcept>

namespace flexstereo::bridge {

void check_locks(const ServerOptions& o) {
  if (o.client_publish.topics.empty() && o.services.empty() && o.parameters.empty()) return;
  // An acting capability is a door into the aircraft: never without TLS and an authenticated client.
  const std::string what = !o.client_publish.topics.empty() ? "clientPublish" : !o.services.empty() ? "services" : "parameters";
  if (!o.tls.enabled()) throw std::invalid_argument("bridge: " + what + " needs TLS (tls: true, certfile, keyfile)");
  if (o.auth_token.empty() && o.tls.client_ca_file.empty())
    throw std::invalid_argument("bridge: " + what + " needs client authentication (auth_token_file or client_ca_file)");
  if (!(o.client_publish.max_rate_hz > 0.0) || !(o.client_publish.burst >= 1.0))
    throw std::invalid_argument("bridge: client publish rate must be > 0 Hz with a burst >= 1");
}

std::shared_ptr<boost::asio::ssl::context> make_tls_context(const TlsOptions& t) {
  namespace ssl = boost::asio::ssl;
  auto ctx = std::make_shared<ssl::context>(ssl::context::tls_server);
  ctx->set_options(ssl::context::default_workarounds | ssl::context::no_sslv2 | ssl::context::no_sslv3 |
                   ssl::context::no_tlsv1 | ssl::context::no_tlsv1_1 | ssl::context::single_dh_use);
  auto load = [](const std::string& what, const std::string& file, auto&& f) {
    if (!std::ifstream(file).good()) throw std::invalid_argument("bridge TLS: cannot read " + what + " '" + file + "'");
    try {
      f();
    } catch (const std::exception& e) {
      throw std::invalid_argument("bridge TLS: " + what + " '" + file + "': " + e.what());
    }
  };
  load("certificate file", t.cert_file, [&] { ctx->use_certificate_chain_file(t.cert_file); });
  if (t.key_file.empty()) throw std::invalid_argument("bridge TLS: a certificate needs its key file (keyfile)");
  load("key file", t.key_file, [&] { ctx->use_private_key_file(t.key_file, ssl::context::pem); });
  if (!t.client_ca_file.empty()) {
    load("client CA file", t.client_ca_file, [&] { ctx->load_verify_file(t.client_ca_file); });
    ctx->set_verify_mode(ssl::verify_peer | ssl::verify_fail_if_no_peer_cert);
  }
  return ctx;
}

namespace {

/// `token` from a request resource such as `/?token=abc&x=1` ("" if absent).
std::string query_token(const std::string& resource) {
  const auto q = resource.find('?');
  if (q == std::string::npos) return "";
  std::size_t i = q + 1;
  while (i < resource.size()) {
    const auto amp = resource.find('&', i);
    const std::string kv = resource.substr(i, amp == std::string::npos ? std::string::npos : amp - i);
    if (kv.rfind("token=", 0) == 0) return kv.substr(6);
    if (amp == std::string::npos) break;
    i = amp + 1;
  }
  return "";
}

}  // namespace

std::string presented_token(const std::string& resource, const std::string& authorization_header) {
  const std::string token = query_token(resource);
  const std::string bearer = "Bearer ";
  if (token.empty() && authorization_header.rfind(bearer, 0) == 0) return authorization_header.substr(bearer.size());
  return token;
}

bool same_secret(const std::string& a, const std::string& b) {
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i % std::max<std::size_t>(b.size(), 1)]);
  return diff == 0;
}

}  // namespace flexstereo::bridge
