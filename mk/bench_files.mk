# bench (host, long files): imuq replay / eval / plot of a 10 M-row recording, today beside the baseline commit
# (git archive, its library built here), time and peak memory; the table goes to build/bench/files/files.md.
# ROWS=1000000 for a shorter run. About 4.5 GB of files under build/bench/files.
# Then the robotics logs (bench/robotics_files.py): imuq replay of an MCAP bag and of a PX4 ULog, imuq eval against
# the ULog, at ROBOTICS_MB sizes (peak memory per GB of file; about 2.2 GB more files); table in robotics.md.
ROWS ?= 10000000
ROBOTICS_MB ?= 100,1000
.PHONY: bench-files
bench-files: $(BUILD)/libimuq.so $(VENV_STAMP)
	$(VPY) bench/host_files.py $(BUILD) --rows $(ROWS)
	$(VPY) bench/robotics_files.py $(BUILD) --sizes-mb $(ROBOTICS_MB)
BENCH_TARGETS += bench-files
