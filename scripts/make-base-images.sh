#!/usr/bin/env bash
# Builds the base images docker/Dockerfile starts from, debian:bookworm and debian:bookworm-slim, from
# Debian packages with mmdebstrap, and imports them into podman under those names (no image registry
# is involved; docs/deployment.md). Both are `--variant=minbase` (Essential + apt, like Debian's
# official images); the slim one also has dpkg skip documentation, man pages and translations, and keeps
# that rule for every later apt-get install. The packages come from this host's own apt sources
# (FLEXSTEREO_APT_SOURCES, default /etc/apt/sources.list.d/debian.sources or /etc/apt/sources.list),
# so the images see the mirror and versions the host sees.
# Idempotent and cached: each image is a tarball under ${FLEXSTEREO_IMAGE_CACHE:-/var/cache/flexstereo/images}
# named by a key over its recipe (suite, variant, options, sources); an image in podman whose label
# carries the same key is left alone. A second run takes a podman query per image.
#   scripts/make-base-images.sh [--force]    --force: rebuild the tarballs (e.g. for the mirror's updates)
set -euo pipefail
FORCE=0
case ${1:-} in
  --force) FORCE=1 ;;
  -h|--help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; exit 0 ;;
  "") ;;
  *) echo "make-base-images: unknown option '$1'" >&2; exit 2 ;;
esac
CACHE=${FLEXSTEREO_IMAGE_CACHE:-/var/cache/flexstereo/images}
SOURCES=${FLEXSTEREO_APT_SOURCES:-}
if [ -z "$SOURCES" ]; then
  SOURCES=/etc/apt/sources.list.d/debian.sources
  [ -f "$SOURCES" ] || SOURCES=/etc/apt/sources.list
fi
[ -f "$SOURCES" ] || { echo "make-base-images: no apt sources file ($SOURCES)" >&2; exit 1; }
for t in podman mmdebstrap sha256sum; do
  command -v $t >/dev/null || { echo "make-base-images: $t missing (scripts/install-deps.sh)" >&2; exit 1; }
done
SUITE=bookworm
LABEL=org.flexstereo.base-image-key
# What Debian's official images configure for apt (no package caches or translations kept).
APT_OPTS=(
  --aptopt='APT::Install-Recommends "false"'
  --aptopt='Acquire::Languages "none"'
  --aptopt='DPkg::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/*.bin || true"; }'
)
# The slim variant: what debian:bookworm-slim leaves out (copyright files and locale.alias stay).
SLIM_OPTS=(
  --dpkgopt='path-exclude=/usr/share/doc/*' --dpkgopt='path-include=/usr/share/doc/*/copyright'
  --dpkgopt='path-exclude=/usr/share/man/*' --dpkgopt='path-exclude=/usr/share/info/*'
  --dpkgopt='path-exclude=/usr/share/groff/*' --dpkgopt='path-exclude=/usr/share/lintian/*'
  --dpkgopt='path-exclude=/usr/share/locale/*' --dpkgopt='path-include=/usr/share/locale/locale.alias'
)

# make_image TAG [mmdebstrap options...]
make_image() {
  local tag=$1; shift
  local key
  key=$(printf '%s\n' "v2" "$SUITE" minbase "${APT_OPTS[@]}" "$@" | cat - "$SOURCES" | sha256sum | cut -c1-16)
  local name=docker.io/library/debian:$tag tar="$CACHE/debian-$tag-$key.tar"
  if [ $FORCE -eq 0 ] && [ "$(podman image inspect --format "{{index .Labels \"$LABEL\"}}" "$name" 2>/dev/null)" = "$key" ]; then
    echo "make-base-images: $name up to date ($key)"
    return
  fi
  if [ $FORCE -eq 1 ] || [ ! -s "$tar" ]; then
    echo "make-base-images: building $tar"
    mkdir -p "$CACHE"
    rm -f "$CACHE"/debian-"$tag"-*.tar
    # merged /usr by mmdebstrap's hook, as Debian's images have it, without the usrmerge package (and perl)
    nice -n 10 mmdebstrap --quiet --variant=minbase --mode=root --format=tar \
      --hook-dir=/usr/share/mmdebstrap/hooks/merged-usr "${APT_OPTS[@]}" "$@" \
      --customize-hook='rm -rf "$1"/var/lib/apt/lists/* "$1"/var/log/*.log "$1"/var/cache/ldconfig/aux-cache' \
      "$SUITE" "$tar.part" "$SOURCES"
    mv "$tar.part" "$tar"
  fi
  local old
  old=$(podman image inspect --format '{{.Id}}' "$name" 2>/dev/null || true)
  podman import --quiet --change "CMD [\"bash\"]" --change "LABEL $LABEL=$key" "$tar" "$name" >/dev/null
  [ -z "$old" ] || podman rmi "$old" >/dev/null 2>&1 || true   # the replaced image, unless still in use
  echo "make-base-images: imported $name ($key, $(du -m "$tar" | cut -f1) MB)"
}

make_image bookworm
make_image bookworm-slim "${SLIM_OPTS[@]}"
