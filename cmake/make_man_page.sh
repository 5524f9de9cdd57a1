#!/usr/bin/env bash
# Writes the vgrade(1) man page from the program's own help: `vgrade --version`, `vgrade --help`
# and the --help of every subcommand it lists (recursively: `vgrade fields slice`), so the page
# says what the binary does. Run by the build (cmake/Install.cmake).
#
#   make_man_page.sh VGRADE_BINARY OUTPUT
set -euo pipefail
vgrade=$1
out=$2

# Preformatted roff: backslashes and minus signs escaped (so options copy as ASCII hyphens), a
# leading . or ' protected from being read as a request.
roff_text() {
  sed -e 's/\\/\\e/g' -e 's/-/\\-/g' -e "s/^\([.']\)/\\\\\&\1/"
}

# The names in a help text's "Subcommands:" section (two-space indent, then the name).
subcommands() {
  awk '/^Subcommands:/ {in_list = 1; next}
       in_list && /^[^ ]/ {in_list = 0}
       in_list && /^  [a-z]/ {print $1}'
}

# One "COMMANDS" subsection per subcommand, then its own subcommands.
command_sections() {
  local name
  for name in $(printf '%s\n' "$2" | subcommands); do
    local help
    help=$("$vgrade" $1 "$name" --help)
    printf '.SS "vgrade %s"\n.nf\n' "$(printf '%s' "${1:+$1 }$name" | roff_text)"
    printf '%s\n' "$help" | roff_text
    printf '.fi\n'
    command_sections "${1:+$1 }$name" "$help"
  done
}

version=$("$vgrade" --version)
top_help=$("$vgrade" --help)
# The description is the text before the first "Usage:" line, as one paragraph.
description=$(printf '%s\n' "$top_help" | sed -n '/^Usage:/q;p' | tr '\n' ' ' | sed 's/ *$//')
# Everything from "Usage:" on, without the subcommand list (it becomes COMMANDS).
options=$(printf '%s\n' "$top_help" | sed -n '/^Usage:/,$p' | sed '/^Subcommands:/,$d')

tmp="$out.tmp"
mkdir -p "$(dirname "$out")"
{
  printf '.TH VGRADE 1 "" "%s" "User Commands"\n' "$(printf '%s' "$version" | roff_text)"
  printf '.SH NAME\nvgrade \\- process planning for site-specific control in additive manufacturing\n'
  printf '.SH SYNOPSIS\n.B vgrade\n.RI [ OPTIONS ] " COMMAND " [ ARGS ]\n'
  printf '.SH DESCRIPTION\n'
  printf '%s\n' "$description" | roff_text
  printf '.SH OPTIONS\n.nf\n'
  printf '%s\n' "$options" | roff_text
  printf '.fi\n.SH COMMANDS\n'
  command_sections "" "$top_help"
  printf '.SH EXIT STATUS\n'
  printf '0 on success, 1 when a batch variant failed, 2 for bad input (a usage error, an invalid\n'
  printf 'job or mesh), 3 for an internal error, 130 when interrupted.\n'
} > "$tmp"
mv "$tmp" "$out"
