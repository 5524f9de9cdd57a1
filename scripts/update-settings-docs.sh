#!/usr/bin/env bash
# Regenerates the settings tables of docs/job-format.md (between <!-- settings:<group> --> and
# <!-- /settings:<group> -->) from the built binary's `vgrade settings --markdown`.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-build/release/tools/vgrade}
"$bin" settings --markdown > /tmp/vgrade-settings.md
python3 - "$PWD/docs/job-format.md" /tmp/vgrade-settings.md <<'PY'
import re, sys
docs_path, generated_path = sys.argv[1], sys.argv[2]
docs, generated = open(docs_path).read(), open(generated_path).read()
for m in re.finditer(r'<!-- settings:(\w+) -->\n.*?<!-- /settings:\1 -->', generated, re.S):
    block = m.group(0)
    group = m.group(1)
    pattern = re.compile(r'<!-- settings:%s -->\n.*?<!-- /settings:%s -->' % (group, group), re.S)
    if not pattern.search(docs):
        sys.exit('docs/job-format.md: no markers for group ' + group)
    docs = pattern.sub(lambda _: block, docs)
open(docs_path, 'w').write(docs)
PY
echo "docs/job-format.md: settings tables regenerated from $bin"
