# kiln::solver_io: solver output (netCDF WRF/CM1/plain, HDF5) read a brick at a time.
kiln_add_library(kiln_solver_io kiln::solver_io src/solver_file.cpp src/netcdf_file.cpp src/hdf5_file.cpp src/synthetic.cpp)
target_link_libraries(kiln_solver_io PRIVATE kiln::core fmt::fmt netCDF::netcdf HDF5::HDF5)
