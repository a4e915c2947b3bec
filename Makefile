# The two set-up commands of the README, and the steps behind them.
#   make demo   install missing deps, build the release preset, run the firmware on the default replay
#   make test   install missing deps, build, run the test suite; with CI=true also the qemu HIL
#               guest tests, TSan, ASan+UBSan and the aarch64 cross build under qemu-aarch64, and a
#               60 s libFuzzer run per parser
JOBS ?= $(shell nproc)
CI ?=

.PHONY: demo test deps build test-release test-hil test-tsan test-asan test-fuzz test-cross bench deb clean

deps:
	@toolchain/install-deps.sh $(if $(filter true,$(CI)),--cross --sanitize,)

build: deps
	@echo "== make $@: start $$(date -u +%T)"
	cmake --preset release
	cmake --build --preset release -j $(JOBS)

demo: build
	@tools/demo.sh build/release

test: test-release $(if $(filter true,$(CI)),test-hil test-tsan test-asan test-fuzz test-cross,)
	@echo "== make test: done $$(date -u +%T)"

test-release: build
	@echo "== make $@: start $$(date -u +%T)"
	ctest --preset release -j $(JOBS)

# The drivers against real kernel interfaces: Debian's own kernel under qemu (docs/hil.md); the
# guest runs one test binary at a time (RUN_SERIAL).
test-hil: build
	@echo "== make $@: start $$(date -u +%T)"
	@toolchain/install-deps.sh --hil
	ctest --test-dir build/release -L hil

# TSan: the `unit` tests of the layers with threads (rt, hal, drivers, firmware; the preset's
# VIO_TEST_MODULES): vio_core and tools start none, and ThreadSanitizer reports only races between
# threads, so their single-threaded numerics run under ASan+UBSan instead. Also (VIO_TEST_PROGRAMS,
# both sanitizer presets) the two pipeline-level fault cases: bad IMU stamps and a CAN bus that
# refuses frames, through every thread of the pipeline and the publisher (8-11 s each here under
# TSan). The visual-inertial IMU and camera-input fault cases pass under TSan too
# (-DVIO_TEST_LABELS='unit;faults': 12 passed, the paced one skips itself; 10.5 min with the two
# above), too long for CI's budget.
test-tsan: deps
	@echo "== make $@: start $$(date -u +%T)"
	cmake --preset tsan
	cmake --build --preset tsan -j $(JOBS)
	ctest --preset tsan -j $(JOBS) -L 'unit|faults'

# ASan+UBSan: the `unit` tests, less the smoother's synthetic accuracy scenarios for the time offset,
# the extrinsic and the wheel speed (1.5-3 min each here, 815 test-seconds together; the same code
# runs here in the allocation runs, SmootherAlloc.*, with each of those options on). The sanitizer and
# cross presets build only the `unit` programs (VIO_TEST_LABELS) and the two cheap fault cases
# (VIO_TEST_PROGRAMS). The whole fault matrix passes here too (configure with
# -DVIO_TEST_LABELS='unit;faults', then `ctest --preset asan -L faults`: 17 passed, the paced one
# skips itself), but it made CI 84 of its 90 minutes, so it is not run by default; the long
# `e2e` accuracy replays stay in the release preset only (about 10x slower here).
test-asan: deps
	@echo "== make $@: start $$(date -u +%T)"
	cmake --preset asan
	cmake --build --preset asan -j $(JOBS)
	ctest --preset asan -j $(JOBS) -L 'unit|faults' \
	  -E '^(SlidingWindowSmoother\.(EstimatesTheCameraImuTimeOffsetOnline|TimeOffsetStaysWithinItsHardBound|Refines[A-Za-z]+)|SmootherWheelSpeed\.(FixesTheScaleOfAMonocularDrive|WorksWithoutTheNonHolonomicFactor|AWrongWheelScaleDragsTheTrajectoryScale|AHoleInTheFeedLeavesThoseStatesWithoutTheFactor))$$'

# Every parser's libFuzzer target for VIO_FUZZ_SECONDS (60 s) from its seed corpus; a finding fails.
test-fuzz:
	@echo "== make $@: start $$(date -u +%T)"
	@toolchain/install-deps.sh --sanitize
	cmake --preset fuzz
	cmake --build --preset fuzz -j $(JOBS) --target vio_fuzzers
	ctest --preset fuzz -j $(JOBS)

# The aarch64 build's `unit` tests under qemu-aarch64, less the smoother scenarios that take 0.5-4 min
# each there (time offset, extrinsic, moving start, wheel speed, the stereo/wheel/online-calibration allocation runs:
# 968 of the 1414 test-seconds summed over the stage's tests). The mono and stereo scenarios and the
# mono allocation run stay, so the estimator's numerics are still checked on the target's arithmetic.
test-cross:
	@echo "== make $@: start $$(date -u +%T)"
	@toolchain/install-deps.sh --cross
	toolchain/make-arm64-sysroot.sh build/sysroot-arm64
	cmake --preset aarch64
	cmake --build --preset aarch64 -j $(JOBS)
	ctest --preset aarch64 -j $(JOBS) \
	  -E '^(SlidingWindowSmoother\.(EstimatesTheCameraImuTimeOffsetOnline|TimeOffsetStaysWithinItsHardBound|Refines[A-Za-z]+)|SmootherAlloc\.(StereoSteadyState|OnlineCalibration|WheelSpeedAndNonHolonomic)[A-Za-z]*|SmootherWheelSpeed\.(FixesTheScaleOfAMonocularDrive|WorksWithoutTheNonHolonomicFactor|AWrongWheelScaleDragsTheTrajectoryScale|AHoleInTheFeedLeavesThoseStatesWithoutTheFactor)|VisualInertialInitializer\.MovingStart[A-Za-z]+)$$'

deb: build
	cmake --build --preset release --target deb

bench: build
	ctest --test-dir build/release -L bench -V

clean:
	rm -rf build
