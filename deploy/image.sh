#!/usr/bin/env bash
# Builds the AToM Gym container image (deploy/Dockerfile) with podman: installs the container
# tools if missing, makes the two Debian 12 base images the Dockerfile starts FROM when they
# are not in podman's storage yet, builds atom-gym:latest and prints its size.
#
#   deploy/image.sh            (./run image)
#
# Base images. No registry is reachable from this machine, so `debian:12` and `debian:12-slim`
# cannot be pulled; they are made here from Debian's packages instead:
#   debian:12        debootstrap --variant=minbase bookworm, from the mirror this machine's apt
#                    uses, apt sources bookworm, bookworm-updates and bookworm-security, apt's
#                    package cache and lists emptied.
#   debian:12-slim   the same root file system without /usr/share/{doc,man,info,locale,…} and
#                    with a dpkg path-exclude file so that later installs skip them too.
# Differences from the official images (which are also minbase bookworm, built by
# debuerreotype from snapshot.debian.org): the packages are whatever the mirror serves on the
# day the base is made (not a dated snapshot), timestamps are not normalised, and there are no
# official image labels. The root file systems are kept as tarballs in $ATOM_IMAGE_CACHE
# (default /var/cache/atom-gym/base) next to their package lists, so re-importing after
# `podman rmi` costs seconds; delete the folder (and the images) to make fresh ones.
# Mirrors: $ATOM_DEBIAN_MIRROR and $ATOM_DEBIAN_SECURITY_MIRROR override the ones read from
# /etc/apt/sources.list.d/*.sources or /etc/apt/sources.list.
#
# Podman runs with deploy/podman/containers.conf (runtime runc, lower ulimits; see that file)
# through CONTAINERS_CONF; nothing in /etc/containers is changed.
set -euo pipefail
cd "$(dirname "$(readlink -f "$0")")/.."

export CONTAINERS_CONF=${CONTAINERS_CONF:-$PWD/deploy/podman/containers.conf}
image=${ATOM_IMAGE:-atom-gym:latest}
cache=${ATOM_IMAGE_CACHE:-/var/cache/atom-gym/base}

fail() { echo "image: $*" >&2; exit 1; }
[[ $(id -u) -eq 0 ]] || fail "run as root (podman's root storage holds the base images, debootstrap needs root)"

deploy/install-deps.sh image

# The URIs of the first apt source (deb822 or one-line) whose suites include $1.
apt_mirror() {
  local suite=$1 f
  for f in /etc/apt/sources.list.d/*.sources; do
    [[ -f "$f" ]] || continue
    awk -v suite="$suite" '
      /^[[:space:]]*$/ { if (uris != "" && found) { print uris; exit } uris = ""; found = 0; next }
      $1 == "URIs:" { uris = $2 }
      $1 == "Suites:" { for (i = 2; i <= NF; i++) if ($i == suite) found = 1 }
      END { if (uris != "" && found) print uris }' "$f"
  done | head -n 1
  for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list; do
    [[ -f "$f" ]] || continue
    awk -v suite="$suite" '$1 == "deb" && $3 == suite { print $2; exit }' "$f"
  done | head -n 1
}

# The debootstrap tree being made; removed on exit (after unmounting what a failed
# debootstrap may have left mounted in it).
root=""
remove_root() {
  [[ -n "$root" && -d "$root" ]] || return 0
  umount -q "$root/proc" "$root/sys" 2>/dev/null || true
  rm -rf --one-file-system "$root"
}
trap remove_root EXIT

make_base_tarballs() {
  local mirror security
  mirror=${ATOM_DEBIAN_MIRROR:-$(apt_mirror bookworm | head -n 1)}
  security=${ATOM_DEBIAN_SECURITY_MIRROR:-$(apt_mirror bookworm-security | head -n 1)}
  [[ -n "$mirror" ]] || fail "no Debian mirror for bookworm in /etc/apt/sources.list(.d); set ATOM_DEBIAN_MIRROR"
  [[ -n "$security" ]] || security=http://deb.debian.org/debian-security
  mkdir -p "$cache"
  root=$(mktemp -d "$cache/rootfs.XXXXXX")
  echo "image: debootstrap --variant=minbase bookworm from $mirror (about a minute)"
  debootstrap --variant=minbase bookworm "$root" "$mirror" >"$cache/debootstrap.log" 2>&1 \
    || fail "debootstrap failed; see $cache/debootstrap.log"

  rm -f "$root/etc/apt/sources.list"
  cat >"$root/etc/apt/sources.list.d/debian.sources" <<EOF
Types: deb
URIs: $mirror
Suites: bookworm bookworm-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
URIs: $security
Suites: bookworm-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
  # As in the official images: no package cache, no lists, no host name or resolver of this host.
  rm -rf "$root"/var/cache/apt/archives/*.deb "$root"/var/cache/apt/*.bin "$root"/var/lib/apt/lists/* \
         "$root"/var/log/* "$root"/tmp/* "$root"/root/.cache
  : >"$root/etc/hostname"
  : >"$root/etc/resolv.conf"
  chroot "$root" dpkg-query -W -f='${Package} ${Version}\n' >"$cache/packages.txt"
  tar -C "$root" --numeric-owner --sort=name -cf "$cache/debian-12.tar" .

  # Slim: the documentation, manual pages and translations go, now and for later installs.
  cat >"$root/etc/dpkg/dpkg.cfg.d/atom-gym-slim" <<'EOF'
# debian:12-slim made by AToM Gym's deploy/image.sh: no documentation or translations.
path-exclude /usr/share/doc/*
path-include /usr/share/doc/*/copyright
path-exclude /usr/share/man/*
path-exclude /usr/share/info/*
path-exclude /usr/share/locale/*
path-include /usr/share/locale/locale.alias
path-exclude /usr/share/lintian/*
path-exclude /usr/share/linda/*
EOF
  find "$root/usr/share/doc" -mindepth 1 -not -name copyright -not -type d -delete
  find "$root/usr/share/doc" -mindepth 1 -type d -empty -delete
  rm -rf "$root"/usr/share/man/* "$root"/usr/share/info/* "$root"/usr/share/lintian/* "$root"/usr/share/linda/*
  find "$root/usr/share/locale" -mindepth 1 -maxdepth 1 -not -name locale.alias -exec rm -rf {} +
  tar -C "$root" --numeric-owner --sort=name -cf "$cache/debian-12-slim.tar" .
  remove_root
  echo "mirror $mirror" >"$cache/source.txt"
  echo "security $security" >>"$cache/source.txt"
  date -u +"made %Y-%m-%dT%H:%M:%SZ" >>"$cache/source.txt"
}

import_base() {  # tag tarball
  local tag=$1 tarball=$2
  podman import --quiet \
    --change 'ENV PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin' \
    --change 'CMD ["bash"]' \
    --change 'LABEL org.atom-gym.base-image=deploy/image.sh' \
    --message "AToM Gym base image (deploy/image.sh): debootstrap minbase bookworm" \
    "$tarball" "$tag" >/dev/null || fail "podman import of $tarball as $tag failed"
  echo "image: made base image $tag ($(podman image inspect --format '{{.Size}}' "$tag" | numfmt --to=si)B)"
}

if ! podman image exists debian:12 || ! podman image exists debian:12-slim; then
  start=$SECONDS
  if [[ ! -f "$cache/debian-12.tar" || ! -f "$cache/debian-12-slim.tar" ]]; then
    make_base_tarballs
  fi
  podman image exists debian:12 || import_base debian:12 "$cache/debian-12.tar"
  podman image exists debian:12-slim || import_base debian:12-slim "$cache/debian-12-slim.tar"
  echo "image: base images ready in $((SECONDS - start)) s"
fi

start=$SECONDS
echo "image: podman build -f deploy/Dockerfile -t $image . (a cold build compiles the project: ≈ 10 min)"
# --format docker: the OCI image format has no HEALTHCHECK (podman would drop it with a warning).
podman build --runtime runc --format docker --ignorefile deploy/Dockerfile.dockerignore \
  -f deploy/Dockerfile -t "$image" . || fail "podman build of deploy/Dockerfile failed"
size=$(podman image inspect --format '{{.Size}}' "$image")
echo "image: built $image in $((SECONDS - start)) s; size $(numfmt --to=si "$size")B ($size bytes)"
