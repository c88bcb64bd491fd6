# pointlight: common tasks. `make test` is what CI runs (see .ci/run).
MOCAP ?= ../shared/data
CARGO ?= cargo
MODEL ?= models/prior-v1.bin
# The files whose bodies make the prior's default bone lengths: every rig of the shared data but
# cgspeed's Daz-friendly one, a retarget onto a figure with 23 cm between the shoulder joints and
# 37 cm thighs (docs/eval.md, "Default body"). Every file trains the pose prior.
LENGTHS_FROM ?= cmu-cc-bvh/** cmu-asf-bvh/** asf-amc/**
LENGTHS_FLAGS = $(foreach glob,$(LENGTHS_FROM),--lengths-from '$(glob)')

.PHONY: all build test lint print-lengths-from check-model train-prior bench eval eval-quick eval-video example fuzz

all: build

build:
	$(CARGO) build --release --workspace

## Formatting and lints, then the tests of every crate (the model-versioning check among them:
## crates/cli/tests/released_model.rs runs what `make check-model` runs).
test: lint
	$(CARGO) test --workspace --all-targets

lint:
	$(CARGO) fmt --all --check
	$(CARGO) clippy --workspace --all-targets -- -D warnings
	RUSTDOCFLAGS='-D warnings' $(CARGO) doc --no-deps --workspace --quiet

## The committed model loads, its checksum holds, and (where $(MOCAP) exists) retraining reproduces it bit for bit.
check-model:
	MOCAP=$(MOCAP) MODEL=$(MODEL) bash scripts/check-model.sh

## Fit the upper- and lower-body prior on a mocap dump and write $(MODEL) and its model card.
train-prior:
	$(CARGO) run --release -p pointlight-cli --bin train-prior -- fit $(MOCAP) --output $(MODEL) --frame-rates models/frame-rates.txt $(LENGTHS_FLAGS) --evidence models/heldout-k.json

print-lengths-from:
	@echo '$(LENGTHS_FROM)'

## Benchmarks: every table is printed with medians measured in one run.
bench:
	bash scripts/bench.sh

## Held-out evaluation (leave subject 002 out); prints the table and writes docs/eval.md.
eval:
	MOCAP=$(MOCAP) LENGTHS_FROM="$(LENGTHS_FROM)" bash scripts/eval.sh

eval-quick:
	MOCAP=$(MOCAP) LENGTHS_FROM="$(LENGTHS_FROM)" bash scripts/eval.sh --quick

## The whole path from video (about 30 min): held-out clips rendered in Blender, MediaPipe Pose on
## the frames (PYTHON must import mediapipe), then reconstruct; writes docs/eval-video.md.
PYTHON ?= python3
eval-video:
	$(CARGO) run --release -p pointlight-eval --bin eval -- video --mocap $(MOCAP) $(LENGTHS_FLAGS) --python $(PYTHON) --output docs/eval-video.md

## Regenerate the shipped example from the shared mocap, its video too (Blender, and PYTHON with OpenCV).
example:
	$(CARGO) run --release -p pointlight-eval --bin eval -- make-example --mocap $(MOCAP) --out examples --video --python $(PYTHON)

## Run each fuzz target for FUZZ_SECONDS, one at a time (see fuzz/README.md; needs `cargo install cargo-fuzz`).
FUZZ_SECONDS ?= 60
FUZZ_TARGETS ?= bvh asf_amc pose2d pose3d import_openpose import_coco import_mediapipe model frame_rates joint_map gmm_csv annotate_post annotate_session
fuzz:
	cd fuzz && ./seed.sh
	cd fuzz && for target in $(FUZZ_TARGETS); do \
	  RUSTC_BOOTSTRAP=1 cargo fuzz run -O -s none $$target -- -max_total_time=$(FUZZ_SECONDS) -max_len=12000 -rss_limit_mb=2048 -timeout=10 || exit 1; \
	done
