# mk/library.mk — libswkdd as an installable library: the shared library with its soname,
# swkdd.pc, and `make install` / `make uninstall`. Included by the Makefile, which owns
# the core objects ($(CORE_OBJ)) and libswkdd.a.
#
#   make install [PREFIX=/usr/local] [DESTDIR=] [BINDIR= LIBDIR= INCLUDEDIR= PKGCONFIGDIR=]
#
# installs bin/swkdd, lib/libswkdd.a, lib/libswkdd.so.MAJOR.MINOR.PATCH (soname
# libswkdd.so.MAJOR) with the link libswkdd.so, include/swkdd.h and lib/pkgconfig/swkdd.pc.
# The release number has one source: the SWKDD_VERSION_* lines of core/swkdd.h.

version_part  = $(shell awk '$$2 == "SWKDD_VERSION_$(1)" { print $$3 }' core/swkdd.h)
LIB_MAJOR    := $(call version_part,MAJOR)
LIB_VERSION  := $(LIB_MAJOR).$(call version_part,MINOR).$(call version_part,PATCH)
LIB_SONAME   := libswkdd.so.$(LIB_MAJOR)
LIB_SHARED   := libswkdd.so.$(LIB_VERSION)

PREFIX       ?= /usr/local
BINDIR       ?= $(PREFIX)/bin
LIBDIR       ?= $(PREFIX)/lib
INCLUDEDIR   ?= $(PREFIX)/include
PKGCONFIGDIR ?= $(LIBDIR)/pkgconfig

# The core objects go into the shared library too, so they are position-independent.
$(B)/core/%.o: CFLAGS += -fPIC

# The shared library exports exactly the functions swkdd.h declares: the version script
# is made from the header, so the core's internal swkdd_ helpers stay local and never
# become part of the ABI. Every library the core uses is linked in, so a program needs
# only -lswkdd. --no-undefined is left out under the sanitizers, whose runtime resolves
# its names when the program loads.
$(B)/libswkdd.map: core/swkdd.h
	@mkdir -p $(dir $@)
	{ echo '{ global:'; sed -n 's/^[a-z].*[ *]\(swkdd_[a-z0-9_]*\)(.*/    \1;/p' $< | sort -u; \
	  echo '  local: *; };'; } >$@

SO_LDFLAGS = -shared -Wl,-soname,$(LIB_SONAME) -Wl,--version-script=$(B)/libswkdd.map
ifneq ($(SAN),1)
SO_LDFLAGS += -Wl,--no-undefined
endif

$(B)/$(LIB_SHARED): $(CORE_OBJ) $(B)/libswkdd.map
	$(CC) $(LDFLAGS) $(SO_LDFLAGS) $(CORE_OBJ) $(LDLIBS_CORE) -o $@

# The soname and development links, in the build directory as they will be installed.
$(B)/libswkdd.so: $(B)/$(LIB_SHARED)
	ln -sf $(LIB_SHARED) $(B)/$(LIB_SONAME)
	ln -sf $(LIB_SONAME) $@

# swkdd.pc for the installed paths: Libs.private / Requires.private are what a static link
# (pkg-config --static) needs; CHOLMOD and FLANN have no usable .pc (see the Makefile).
PC_LIBDIR     = $(patsubst $(PREFIX)/%,$${prefix}/%,$(LIBDIR))
PC_INCLUDEDIR = $(patsubst $(PREFIX)/%,$${prefix}/%,$(INCLUDEDIR))
define SWKDD_PC
prefix=$(PREFIX)
libdir=$(PC_LIBDIR)
includedir=$(PC_INCLUDEDIR)

Name: swkdd
Description: SWKDD descriptors and Laplace-Beltrami spectra of 3D skull meshes: similarity and alignment
Version: $(LIB_VERSION)
Requires.private: $(PKGS_CORE)
Cflags: -I$${includedir}
Libs: -L$${libdir} -lswkdd
Libs.private: $(NOPC_CORE) $(NOPC_SYS)
endef
export SWKDD_PC

.PHONY: install uninstall
install: $(B)/swkdd $(B)/libswkdd.a $(B)/libswkdd.so
	install -d $(DESTDIR)$(BINDIR) $(DESTDIR)$(LIBDIR) $(DESTDIR)$(INCLUDEDIR) $(DESTDIR)$(PKGCONFIGDIR)
	install -m 0755 $(B)/swkdd $(DESTDIR)$(BINDIR)/swkdd
	install -m 0644 $(B)/libswkdd.a $(DESTDIR)$(LIBDIR)/libswkdd.a
	install -m 0755 $(B)/$(LIB_SHARED) $(DESTDIR)$(LIBDIR)/$(LIB_SHARED)
	ln -sf $(LIB_SHARED) $(DESTDIR)$(LIBDIR)/$(LIB_SONAME)
	ln -sf $(LIB_SONAME) $(DESTDIR)$(LIBDIR)/libswkdd.so
	install -m 0644 core/swkdd.h $(DESTDIR)$(INCLUDEDIR)/swkdd.h
	printf '%s\n' "$$SWKDD_PC" >$(DESTDIR)$(PKGCONFIGDIR)/swkdd.pc
	chmod 0644 $(DESTDIR)$(PKGCONFIGDIR)/swkdd.pc
	@# the loader's cache, for an install into the running system
	@if [ -z "$(DESTDIR)" ] && [ "$$(id -u)" = 0 ] && command -v ldconfig >/dev/null; then ldconfig; fi

uninstall:
	rm -f $(DESTDIR)$(BINDIR)/swkdd $(DESTDIR)$(LIBDIR)/libswkdd.a \
	    $(DESTDIR)$(LIBDIR)/$(LIB_SHARED) $(DESTDIR)$(LIBDIR)/$(LIB_SONAME) \
	    $(DESTDIR)$(LIBDIR)/libswkdd.so $(DESTDIR)$(INCLUDEDIR)/swkdd.h \
	    $(DESTDIR)$(PKGCONFIGDIR)/swkdd.pc
	@if [ -z "$(DESTDIR)" ] && [ "$$(id -u)" = 0 ] && command -v ldconfig >/dev/null; then ldconfig; fi
