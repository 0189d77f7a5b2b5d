# The two commands of the README. Both do all set-up on a fresh Debian machine with Python 3.11.
.PHONY: setup demo test

setup:
	bash scripts/setup.sh

# The main job on the embedded data: the catalogue, its renders at 1024x768 and table 4.1's frame times.
demo: setup
	.venv/bin/sumie meshes
	.venv/bin/sumie textures -o results/_demo/textures
	for m in bunny bunny10k cow airplane bone bunny-2503 sphere-482 sphere-58082 cartoon-airplane cartoon-airplane-855k bamboo; do \
		.venv/bin/sumie render $$m -o results/_demo/$$m.png || exit 1; done
	.venv/bin/sumie bench bunny-2503 sphere-482 sphere-58082 cartoon-airplane cartoon-airplane-855k bamboo --frames 30

test: setup
	.venv/bin/python -m pytest -q tests
