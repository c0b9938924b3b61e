#pragma once
// Who may connect: the locks on the acting capabilities (checked at start), the TLS context (loaded at
// start so a bad file fails there, not at the first client) and the client token.
#include <boost/asio/ssl/context.hpp>

#include <memory>
#include <string>

#include "flexstereo/bridge/server.hpp"

namespace flexstereo::bridge {

/// Throws std::invalid_argument when an acting capability (clientPublish, services, parameters) is on
/// without TLS and client authentication, or its rate limit is unusable.
void check_locks(const ServerOptions& options);

/// TLS 1.2+ server context; with a client CA, clients must present a certificate it signed.
std::shared_ptr<boost::asio::ssl::context> make_tls_context(const TlsOptions& tls);

/// The token a client presented: `?token=...` in the request resource, else `Authorization: Bearer ...`.
std::string presented_token(const std::string& resource, const std::string& authorization_header);
/// Equal-time comparison: a token check must not tell an attacker how many leading bytes were right.
bool same_secret(const std::string& a, const std::string& b);

}  // namespace flexstereo::bridge
