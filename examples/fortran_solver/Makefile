# A Fortran solver's Makefile (WRF, CM1 and most Fortran codes build this
# way): kiln through pkg-config. With kiln in a prefix of its own:
#   make PKG_CONFIG_PATH=/opt/kiln/lib/pkgconfig
FC = mpifort
FFLAGS ?= -O2
KILN_FFLAGS := $(shell pkg-config --cflags kiln-fortran)
KILN_LIBS := $(shell pkg-config --libs kiln-fortran)
# Finds libkiln at run time without LD_LIBRARY_PATH (not needed in /usr).
KILN_RPATH := -Wl,-rpath,$(shell pkg-config --variable=libdir kiln)

fortran_solver: fortran_solver.f90
	$(FC) $(FFLAGS) $(KILN_FFLAGS) -o $@ $< $(KILN_LIBS) $(KILN_RPATH)

clean:
	rm -f fortran_solver *.o *.mod

.PHONY: clean
