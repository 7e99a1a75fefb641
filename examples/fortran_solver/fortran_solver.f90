! SPDX-License-Identifier: Apache-2.0
! A small MPI "solver" in Fortran that uses kiln as a CFD code would: a 2-D
! pencil decomposition (x whole, y and z split), double-precision fields of
! the owned cells only (no ghost cells: kiln exchanges the layer it needs),
! a time loop over the demo's moving star, a kiln_render call per view per
! step, one dump file per team per step, and the end-of-run marker.
! `kiln finish DUMPDIR --out IMAGES` turns the dumps into the same images as
! the C example and `kiln demo`. Built against an installed kiln, by CMake
! or by the Makefile beside this file (pkg-config).
!
!   mpirun -np 4 fortran_solver DUMPDIR [GRID] [WIDTH] [HEIGHT] [DUMPS] [TEAM]
program fortran_solver
  use mpi
  use kiln
  use, intrinsic :: iso_c_binding, only: c_ptr, c_float
  implicit none
  integer :: ierr, rank, nranks, dims(3), coord(3), n, width, height, dumps, team, step, a, i, j, k, kerr
  character(len=512) :: root, arg
  real(8), allocatable :: density(:, :, :)
  real(c_float) :: transfer(5, 9)
  type(kiln_view) :: views(2)
  type(kiln_brick) :: brick
  type(c_ptr) :: session
  double precision :: x, y, z, time

  call MPI_Init(ierr)
  call MPI_Comm_rank(MPI_COMM_WORLD, rank, ierr)
  call MPI_Comm_size(MPI_COMM_WORLD, nranks, ierr)
  if (command_argument_count() < 1) then
    if (rank == 0) print '(a)', 'usage: fortran_solver DUMPDIR [GRID] [WIDTH] [HEIGHT] [DUMPS] [TEAM]'
    call MPI_Finalize(ierr)
    stop 2
  end if
  call get_command_argument(1, root)
  n = int_arg(2, 64); width = int_arg(3, 256); height = int_arg(4, 256)
  dumps = int_arg(5, 3); team = int_arg(6, 1)

  ! The demo's transfer function: f, r, g, b, a.
  transfer = reshape([0.00, 0.25, 0.02, 0.00, 0.000, 0.10, 0.49, 0.08, 0.01, 0.000, &
                      0.25, 0.85, 0.18, 0.02, 0.019, 0.30, 0.88, 0.25, 0.04, 0.025, &
                      0.50, 1.00, 0.55, 0.08, 0.075, 0.60, 1.00, 0.68, 0.23, 0.100, &
                      0.75, 1.00, 0.88, 0.45, 0.280, 0.85, 1.00, 0.93, 0.65, 0.400, &
                      1.00, 1.00, 1.00, 0.95, 0.800], [5, 9])

  ! This rank's pencil of the n^3 grid on [-1,1]^3: x whole, y and z split.
  dims = [1, 0, 0]
  call MPI_Dims_create(nranks, 3, dims, ierr)
  coord = [mod(rank, dims(1)), mod(rank / dims(1), dims(2)), rank / (dims(1) * dims(2))]
  call kiln_brick_init(brick)
  brick%id = rank
  brick%ghost_width = 1     ! the layer kiln needs around the owned cells ...
  brick%ghost_exchange = 1  ! ... which it exchanges with the neighbours (the arrays hold none)
  do a = 1, 3
    brick%cell_origin(a) = coord(a) * n / dims(a)
    brick%size(a) = (coord(a) + 1) * n / dims(a) - coord(a) * n / dims(a)
    brick%grid_origin(a) = -1d0
    brick%cell_size(a) = 2d0 / n
  end do
  allocate (density(brick%size(1), brick%size(2), brick%size(3)))

  ! The demo's views.
  call kiln_view_init(views(1), 'star')
  views(1)%id = 0
  views(1)%eye = [1.6d0, -3.6d0, 1.5d0]
  views(1)%look_at = 0d0
  views(1)%up = [0d0, 0d0, 1d0]
  views(1)%vertical_fov_degrees = 34d0
  views(1)%width = width
  views(1)%height = height
  views(1)%step = 0.5d0 * 2d0 / n
  views(1)%opacity_unit_length = 2d0 / n
  views(2) = views(1)
  call kiln_view_set_name(views(2), 'star-top')
  views(2)%id = 1
  views(2)%projection = KILN_ORTHOGRAPHIC
  views(2)%eye = [0d0, 0d0, 3d0]
  views(2)%up = [0d0, 1d0, 0d0]
  views(2)%ortho_height = 2.3d0

  call kiln_open_team(session, trim(root), MPI_COMM_WORLD, team, 0, kerr)
  call report(kerr)
  do step = 0, dumps - 1
    ! "Solve": the field at this time, owned cells only.
    time = 0.4d0 * step
    do k = 1, size(density, 3)
      do j = 1, size(density, 2)
        do i = 1, size(density, 1)
          x = -1d0 + (brick%cell_origin(1) + i - 1 + 0.5d0) * brick%cell_size(1)
          y = -1d0 + (brick%cell_origin(2) + j - 1 + 0.5d0) * brick%cell_size(2)
          z = -1d0 + (brick%cell_origin(3) + k - 1 + 0.5d0) * brick%cell_size(3)
          density(i, j, k) = star_value(x, y, z, time)
        end do
      end do
    end do
    ! Visualize.
    call kiln_begin_dump(session, step, kerr); call report(kerr)
    do a = 1, 2
      call kiln_render(session, views(a), brick, density, 0d0, 1d0, transfer, kerr); call report(kerr)
    end do
    call kiln_end_dump(session, kerr); call report(kerr)
  end do
  call kiln_close(session, kerr); call report(kerr)
  ! Every rank's last dump is published: `kiln finish --follow` may stop.
  call MPI_Barrier(MPI_COMM_WORLD, ierr)
  if (rank == 0) then
    call kiln_end_run(trim(root), dumps - 1, kerr); call report(kerr)
  end if
  if (rank == 0) print '(a,i0,a,i0,a,a)', 'fortran_solver: ', nranks, ' ranks, ', dumps, ' dump steps written to ', trim(root)
  call MPI_Finalize(ierr)

contains

  integer function int_arg(index, default)
    integer, intent(in) :: index, default
    int_arg = default
    if (command_argument_count() >= index) then
      call get_command_argument(index, arg)
      read (arg, *) int_arg
    end if
  end function

  ! A visualization failure is reported; the solver goes on.
  subroutine report(status)
    integer, intent(in) :: status
    if (status /= KILN_OK) write (0, '(a,i0,a,a)') 'fortran_solver[', rank, ']: kiln: ', kiln_last_error()
  end subroutine

  ! The star: the formula of kiln's jobs/src/star_field.cpp.
  real(8) function star_value(x, y, z, time)
    double precision, intent(in) :: x, y, z, time
    double precision, parameter :: pi = 3.14159265358979323846d0
    double precision :: r, c, theta, phi, core, shells, s2, cellular, envelope, value
    r = sqrt(x * x + y * y + z * z)
    if (r >= 1d0) then
      star_value = 0d0
      return
    end if
    c = 1d0
    if (r > 0d0) c = max(-1d0, min(1d0, z / r))
    theta = 0d0
    if (r > 0d0) theta = acos(c)
    phi = atan2(y, x)
    core = exp(-(r * r) / (0.28d0 * 0.28d0))
    shells = 0.5d0 + 0.5d0 * sin(2d0 * pi * 5d0 * r - 1.5d0 * time)
    s2 = sin(theta)**2
    cellular = 0.5d0 + 0.5d0 * cos(3d0 * theta) * s2 * s2 * cos(4d0 * phi - 0.6d0 * time) + &
               0.25d0 * cos(2d0 * theta) * sin(5d0 * r + 0.8d0 * time)
    cellular = max(0d0, min(1d0, cellular))
    envelope = sin(pi * min(r / 0.95d0, 1d0))**0.6d0
    value = 0.85d0 * core + 0.6d0 * envelope * shells * cellular
    star_value = max(0d0, min(1d0, value))
  end function

end program fortran_solver
