# The two commands of the README. Both do all set-up on a fresh Debian machine with Python 3.11.
.PHONY: setup demo renders test

setup:
	bash scripts/setup.sh

# The main job on the embedded data: the catalogue, then the demo experiment (a fresh run
# into results/_demo/demo; the committed results/demo comes from scripts/run_experiments.sh).
demo: setup
	.venv/bin/sumie meshes
	.venv/bin/sumie run experiments/demo.toml --out results/_demo/demo

# Every catalogue mesh at 1024x768, the textures, and table 4.1's frame times.
renders: setup
	.venv/bin/sumie textures -o results/_demo/textures
	for m in bunny bunny10k cow airplane bone bunny-2503 sphere-482 sphere-58082 cartoon-airplane cartoon-airplane-855k bamboo; do \
		.venv/bin/sumie render $$m -o results/_demo/$$m.png || exit 1; done
	.venv/bin/sumie bench bunny-2503 sphere-482 sphere-58082 cartoon-airplane cartoon-airplane-855k bamboo --frames 30 \
		--preset faithful

test: setup
	.venv/bin/python -m pytest -q tests
