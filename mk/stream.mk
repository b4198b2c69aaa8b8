# mk/stream.mk - forward-only decompression from a pipe (dctvol-decompress -,
# examples/tool_stream.c; docs/STREAMING.md).

.PHONY: test-stream

test-stream: tools ## dctvol-decompress reading a pipe, a FIFO and stdin (tests/test_stream.sh)
	@echo "== tests/test_stream.sh"; BIN=$(BUILD) bash tests/test_stream.sh
