#!/usr/bin/env bash
# Makes a private CA and a TLS certificate for the coordinator, for deploy/*-tls.json5 and
# deploy/coordinator-acl.json5.
#
#   deploy/make-certs.sh OUTDIR COORDINATOR_NAME [MORE_NAMES...]
#
# COORDINATOR_NAME (and any more names) are the host names or IP addresses workers use in
# --connect tls/NAME:7447; the certificate must carry them or the workers refuse it.
# OUTDIR gets ca.pem (give it to every worker), coordinator.pem and coordinator.key (keep
# those on the coordinator), and ca.key (keep it offline).
set -euo pipefail
if [ $# -lt 2 ]; then
    echo "usage: $0 OUTDIR COORDINATOR_NAME [MORE_NAMES...]" >&2
    exit 2
fi
out=$1
shift
mkdir -p "$out"
san=""
for name in "$@"; do
    if [[ $name =~ ^[0-9.]+$ || $name == *:* ]]; then kind=IP; else kind=DNS; fi
    san="${san:+$san,}$kind:$name"
done
days=825
openssl req -x509 -newkey rsa:3072 -nodes -keyout "$out/ca.key" -out "$out/ca.pem" \
    -days "$days" -subj "/CN=dirloco cluster CA" \
    -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign" 2>/dev/null
openssl req -newkey rsa:3072 -nodes -keyout "$out/coordinator.key" -out "$out/coordinator.csr" \
    -subj "/CN=$1" 2>/dev/null
printf 'subjectAltName=%s\nbasicConstraints=CA:FALSE\nkeyUsage=digitalSignature,keyEncipherment\nextendedKeyUsage=serverAuth\n' "$san" > "$out/coordinator.ext"
openssl x509 -req -in "$out/coordinator.csr" -CA "$out/ca.pem" -CAkey "$out/ca.key" -CAcreateserial \
    -out "$out/coordinator.pem" -days "$days" -extfile "$out/coordinator.ext" 2>/dev/null
rm -f "$out/coordinator.csr" "$out/coordinator.ext" "$out/ca.srl"
chmod 600 "$out/ca.key" "$out/coordinator.key"
echo "$out: ca.pem, coordinator.pem and coordinator.key for $san"
