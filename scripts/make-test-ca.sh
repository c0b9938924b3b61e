#!/usr/bin/env bash
# Creates a TEST DDS-Security set for flexstereo with openssl: a CA (identity + permissions CA), an
# identity per role (onboard, ground: ECDSA P-256 keys, certificates signed by the CA with the subjects
# that bringup/security/permissions_*.xml grant), and the governance and permissions documents of
# bringup/security/ signed by the CA (S/MIME, what Fast DDS's Access-Permissions plugin verifies).
# The result is what bringup/qos/secure_qos.xml expects in /etc/flexstereo/security.
#   scripts/make-test-ca.sh OUT_DIR [--ca-name NAME] [--days N]
# A second run with another OUT_DIR and --ca-name gives an unrelated CA (tests: a "rogue" identity).
# Test material only: keys are unencrypted and the CA key lies next to the certificates.
set -euo pipefail

usage() { sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//'; }
[ "${1:-}" = "--help" ] || [ "${1:-}" = "-h" ] && { usage; exit 0; }
[ $# -ge 1 ] || { usage >&2; exit 2; }
OUT=$1; shift
CA_NAME="flexstereo test CA"
DAYS=3650
while [ $# -gt 0 ]; do
  case $1 in
    --ca-name) CA_NAME=$2; shift 2 ;;
    --days) DAYS=$2; shift 2 ;;
    *) echo "make-test-ca: unknown option '$1'" >&2; exit 2 ;;
  esac
done
SRC="$(cd "$(dirname "$0")/.." && pwd)/bringup/security"
command -v openssl >/dev/null || { echo "make-test-ca: openssl not found (scripts/install-deps.sh)" >&2; exit 1; }
mkdir -p "$OUT"
cd "$OUT"

keygen() { openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:prime256v1 -out "$1" 2>/dev/null; }

keygen ca.key.pem
openssl req -x509 -new -key ca.key.pem -sha256 -days "$DAYS" -subj "/O=flexstereo/CN=$CA_NAME" \
  -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign,digitalSignature" -out ca.cert.pem

for ident in onboard ground; do
  keygen "$ident.key.pem"
  # Subject in the order the permissions' subject_name reads (RFC 2253: CN first).
  openssl req -new -key "$ident.key.pem" -subj "/O=flexstereo/CN=flexstereo-$ident" -out "$ident.csr.pem"
  openssl x509 -req -in "$ident.csr.pem" -CA ca.cert.pem -CAkey ca.key.pem -CAcreateserial -sha256 \
    -days "$DAYS" -extfile <(printf 'basicConstraints=CA:FALSE\nkeyUsage=critical,digitalSignature,keyAgreement\n') \
    -out "$ident.cert.pem" 2>/dev/null
  rm -f "$ident.csr.pem"
  openssl smime -sign -in "$SRC/permissions_$ident.xml" -text -out "$ident.permissions.p7s" \
    -signer ca.cert.pem -inkey ca.key.pem
done
openssl smime -sign -in "$SRC/governance.xml" -text -out governance.p7s -signer ca.cert.pem -inkey ca.key.pem
chmod 600 ./*.key.pem
# Readable by the unprivileged user a container may run as.
chmod 644 ./*.cert.pem ./*.p7s
echo "make-test-ca: $(pwd): ca.cert.pem, {onboard,ground}.{cert,key}.pem, governance.p7s, {onboard,ground}.permissions.p7s"
