# ==== HTTP input ====================================================================
# The tools read a .dcv from an http:// or https:// URL through examples/tool_http.c
# (HTTP/1.1 Range requests with libcurl; docs/REMOTE.md). HTTP=1 builds it in, the
# default when pkg-config finds libcurl (Debian: libcurl4-openssl-dev); HTTP=0 leaves
# it out, and a URL then gives "built without HTTP support". Changing HTTP needs a
# rebuild of the tools (touch examples/tool_http.c).
ifndef HTTP
HTTP := $(shell pkg-config --exists libcurl 2>/dev/null && echo 1 || echo 0)
endif
ifeq ($(HTTP),1)
TOOL_CFLAGS += -DTOOL_HTTP=1 $(shell pkg-config --cflags libcurl 2>/dev/null)
# libcurl is loaded at run time when a URL is opened (dlopen, see tool_http.c):
# linking it would add ~6 MB of resident memory to every tool run.
TOOL_LIBS += -ldl
endif

.PHONY: test-http

# Needs nginx (Debian: nginx); starts its own on 127.0.0.1, as root or not.
test-http: tools ## the tools over http:// from a private nginx (tests/test_http.sh)
	BIN=$(BUILD) bash tests/test_http.sh
# ==== HTTP input ================================================================ end ====
