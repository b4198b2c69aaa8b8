# mk/install.mk - shared library, pkg-config file, make install / uninstall
# (issue 6; docs/LINKING.md).
#   make shared           $(BUILD)/libdctvol.so.MAJOR.MINOR.PATCH (+ .so.MAJOR, .so links),
#                         from $(BUILD)/obj-pic/ (-fPIC -fvisibility=hidden)
#   make pc               $(BUILD)/dctvol.pc from dctvol.pc.in
#   make install          headers, libdctvol.a, the shared library and dctvol.pc under
#                         $(DESTDIR)$(PREFIX); PREFIX LIBDIR INCLUDEDIR PKGCONFIGDIR DESTDIR
#   make uninstall        removes exactly those files (same variables)
#   make test-install     tests/test_install.sh: install into a temporary prefix, build the
#                         consumer (tests/consumer/) outside the tree shared, static and as C++
#   make amalgamation     $(BUILD)/amalgamation/dctvol.c + dctvol.h (tests/amalgamate.sh)
# Needs: pkg-config, binutils (nm, readelf), g++ for the C++ consumer. The installed
# header describes the default configuration: install refuses CFLAGS with -DDCTVOL_*.

PREFIX       ?= /usr/local
LIBDIR       ?= $(PREFIX)/lib
INCLUDEDIR   ?= $(PREFIX)/include
PKGCONFIGDIR ?= $(LIBDIR)/pkgconfig
DESTDIR      ?=
INSTALL      ?= install

# The version lives in include/dctvol.h only.
dctvol_ver = $(shell sed -n 's/^\#define DCTVOL_VERSION_$(1) \([0-9][0-9]*\)$$/\1/p' include/dctvol.h)
VERSION_MAJOR := $(call dctvol_ver,MAJOR)
VERSION_MINOR := $(call dctvol_ver,MINOR)
VERSION_PATCH := $(call dctvol_ver,PATCH)
VERSION      := $(VERSION_MAJOR).$(VERSION_MINOR).$(VERSION_PATCH)

PUB_HDRS     := include/dctvol.h include/dctvol_render.h include/dctvol_stdio.h include/dctvol_thread.h
SO_NAME      := libdctvol.so.$(VERSION_MAJOR)
SO_FILE      := libdctvol.so.$(VERSION)
SO_LIB       := $(BUILD)/$(SO_FILE)
PIC_OBJ      := $(LIB_SRC:lib/%.c=$(BUILD)/obj-pic/lib/%.o)
PC_FILE      := $(BUILD)/dctvol.pc
SO_LDFLAGS   ?= -Wl,--no-undefined -Wl,-z,defs -Wl,-z,relro -Wl,-z,now
# The parallel module's POSIX threads: in libc since glibc 2.34 (then no NEEDED
# is added), in libpthread before.
comma := ,
SO_THREAD_LIBS := $(if $(THREAD_LIBS),-Wl$(comma)--as-needed $(THREAD_LIBS) -Wl$(comma)--no-as-needed)

.PHONY: shared pc install uninstall test-install amalgamation test-amalgamation install-check-config

shared: $(SO_LIB) $(BUILD)/$(SO_NAME) $(BUILD)/libdctvol.so ## the shared library build/libdctvol.so.X.Y.Z (-fvisibility=hidden)

pc: $(PC_FILE) ## build/dctvol.pc for pkg-config (PREFIX, LIBDIR, INCLUDEDIR)

$(BUILD)/obj-pic/lib/%.o: lib/%.c $(HDRS)
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC PIC  $<")
	$(Q)$(CC) $(ALLCFLAGS) -fPIC -fvisibility=hidden -DDCTVOL_BUILD -c $< -o $@

$(SO_LIB): $(PIC_OBJ)
	@$(if $(Q),echo "  LD      $@")
	$(Q)$(CC) -shared $(OPT) $(SAN) -Wl,-soname,$(SO_NAME) $(SO_LDFLAGS) $^ $(LDFLAGS) -lm $(SO_THREAD_LIBS) -o $@

$(BUILD)/$(SO_NAME) $(BUILD)/libdctvol.so: $(SO_LIB)
	$(Q)ln -sf $(SO_FILE) $@

# libdir relative to ${exec_prefix} when it is under PREFIX (relocatable .pc).
pc_rel = $(patsubst $(PREFIX)/%,$${exec_prefix}/%,$(1))
pc_inc = $(patsubst $(PREFIX)/%,$${prefix}/%,$(1))

# Regenerated each time: it depends on variables, not only on files.
$(PC_FILE): dctvol.pc.in include/dctvol.h FORCE
	@mkdir -p $(dir $@)
	$(Q)sed -e 's|@PREFIX@|$(PREFIX)|' -e 's|@LIBDIR@|$(call pc_rel,$(LIBDIR))|' \
	  -e 's|@INCLUDEDIR@|$(call pc_inc,$(INCLUDEDIR))|' -e 's|@VERSION@|$(VERSION)|' dctvol.pc.in >$@

.PHONY: FORCE
FORCE:

install-check-config:
	@if [ -z "$(VERSION_MAJOR)" ] || [ -z "$(VERSION_MINOR)" ] || [ -z "$(VERSION_PATCH)" ]; then \
	  echo "install: cannot read DCTVOL_VERSION_* from include/dctvol.h"; exit 1; fi
	@case " $(CFLAGS) $(OPT) " in *-DDCTVOL_*) \
	  echo "install: CFLAGS configure the library (-DDCTVOL_*): the installed headers describe"; \
	  echo "install: the default configuration only; build that one to install"; exit 1;; esac

install: install-check-config $(LIB_A) shared $(PC_FILE) ## install headers, static + shared library, dctvol.pc (PREFIX=/usr/local, DESTDIR)
	$(INSTALL) -d $(DESTDIR)$(INCLUDEDIR) $(DESTDIR)$(LIBDIR) $(DESTDIR)$(PKGCONFIGDIR)
	$(INSTALL) -m 644 $(PUB_HDRS) $(DESTDIR)$(INCLUDEDIR)/
	$(INSTALL) -m 644 $(LIB_A) $(DESTDIR)$(LIBDIR)/libdctvol.a
	$(INSTALL) -m 755 $(SO_LIB) $(DESTDIR)$(LIBDIR)/$(SO_FILE)
	ln -sf $(SO_FILE) $(DESTDIR)$(LIBDIR)/$(SO_NAME)
	ln -sf $(SO_NAME) $(DESTDIR)$(LIBDIR)/libdctvol.so
	$(INSTALL) -m 644 $(PC_FILE) $(DESTDIR)$(PKGCONFIGDIR)/dctvol.pc

# Removes the files install put and nothing else (directories are left: they
# may be shared, as /usr/local/lib is).
uninstall: ## remove what make install put (same PREFIX, DESTDIR, LIBDIR, ...)
	rm -f $(PUB_HDRS:include/%=$(DESTDIR)$(INCLUDEDIR)/%)
	rm -f $(DESTDIR)$(LIBDIR)/libdctvol.a $(DESTDIR)$(LIBDIR)/$(SO_FILE) \
	  $(DESTDIR)$(LIBDIR)/$(SO_NAME) $(DESTDIR)$(LIBDIR)/libdctvol.so
	rm -f $(DESTDIR)$(PKGCONFIGDIR)/dctvol.pc

test-install: ## install into a temporary prefix and build/run tests/consumer/ against it (tests/test_install.sh)
	+@echo "== tests/test_install.sh"; MAKE="$(MAKE)" BUILD=$(BUILD) CC="$(CC)" bash tests/test_install.sh

# ---- amalgamation: one dctvol.c + dctvol.h ---------------------------------
AMAL_DIR := $(BUILD)/amalgamation
AMAL_CC  ?= $(CC)

amalgamation: $(AMAL_DIR)/dctvol.c ## build/amalgamation/dctvol.c + dctvol.h: the library as two files (tests/amalgamate.sh)

$(AMAL_DIR)/dctvol.c: tests/amalgamate.sh $(LIB_SRC) $(HDRS)
	$(Q)sh tests/amalgamate.sh $(AMAL_DIR)

# dctvol.c with the project's warnings and -Werror under gcc and clang (and
# without the stdio part), the consumer linked against each and run, and the
# C++ consumer on the amalgamated header.
AMAL_COMPILERS ?= gcc clang
test-amalgamation: $(AMAL_DIR)/dctvol.c ## compile the amalgamation -Werror (gcc, clang), run tests/consumer/ on it
	@echo "== amalgamation"; set -e; d=$(AMAL_DIR); fail=0; \
	for cc in $(AMAL_COMPILERS); do \
	  if $$cc $(WARN) -Werror $(OPT) -c $$d/dctvol.c -o $$d/dctvol-$$cc.o && \
	     $$cc $(WARN) -Werror $(OPT) -DDCTVOL_NO_STDIO -c $$d/dctvol.c -o $$d/dctvol-nostdio-$$cc.o && \
	     $$cc $(WARN) -Werror $(OPT) -I$$d tests/consumer/consumer.c $$d/dctvol-$$cc.o -lm $(THREAD_LIBS) -o $$d/consumer-$$cc && \
	     $$d/consumer-$$cc >$$d/consumer-$$cc.out; then \
	    echo "ok   amalgamation with $$cc -Werror (also -DDCTVOL_NO_STDIO): $$(tail -n 1 $$d/consumer-$$cc.out)"; \
	  else cat $$d/consumer-$$cc.out 2>/dev/null || true; echo "FAIL amalgamation with $$cc"; fail=1; fi; \
	done; \
	if g++ -std=c++11 -Wall -Wextra -pedantic -Werror $(OPT) -I$$d tests/consumer/consumer.cpp $$d/dctvol-gcc.o -lm $(THREAD_LIBS) \
	     -o $$d/consumer-cxx && $$d/consumer-cxx >$$d/consumer-cxx.out; then \
	  echo "ok   amalgamated header as C++ (g++ -std=c++11 -pedantic -Werror): $$(tail -n 1 $$d/consumer-cxx.out)"; \
	else echo "FAIL amalgamated header as C++"; fail=1; fi; \
	n=$$(nm $$d/dctvol-gcc.o | awk '$$2 ~ /^[TDRB]$$/ {print $$3}' | grep -vc '^dctvol_' || true); \
	if [ "$$n" -eq 0 ]; then echo "ok   amalgamation defines only dctvol_* global symbols"; \
	else echo "FAIL amalgamation defines $$n global symbols outside dctvol_*"; fail=1; fi; \
	exit $$fail
