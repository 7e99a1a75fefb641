! SPDX-License-Identifier: Apache-2.0
! kiln for Fortran solvers (Fortran 2008, iso_c_binding over kiln.h).
!
!   use kiln
!   type(c_ptr) :: s
!   type(kiln_view) :: view
!   type(kiln_brick) :: brick
!   call kiln_view_init(view, 'star')              ! defaults, then set what differs
!   call kiln_open_team(s, 'dumps', MPI_COMM_WORLD, 16, 0, ierr)
!   do step = ...
!     call kiln_begin_dump(s, step, ierr)
!     call kiln_render(s, view, brick, density, 0.0, 1.0, tf, ierr)   ! real(4) cells(:,:,:)
!     call kiln_end_dump(s, ierr)
!   end do
!   call kiln_close(s, ierr)
!
! kiln_render accepts the arrays a solver already has, including ghost cells:
! character(1) or integer(int8) cells with a color table real(4) ct(4, 0:255),
! real(4) cells with a range and transfer-function points real(4) tf(5, n)
! (f, r, g, b, a), and kiln_render_color for 3- or 4-byte RGB/RGBA cells
! integer(int8) cells(3 or 4, :, :, :). Array extents must be
! brick%size + 2 * brick%ghost_width. ierr is 0 on success; kiln_last_error()
! says what went wrong. Nothing here stops the program.
module kiln
  use, intrinsic :: iso_c_binding
  use, intrinsic :: iso_fortran_env, only: int8, int64
  implicit none
  private

  integer(c_int32_t), parameter, public :: KILN_PERSPECTIVE = 0, KILN_ORTHOGRAPHIC = 1, KILN_LONLAT = 2, &
                                           KILN_NORTH_POLE = 3, KILN_SOUTH_POLE = 4, &
                                           KILN_SPHERE = 5
  integer, parameter, public :: KILN_MAX_HALF_SPACES = 3, KILN_MAX_SHELL_RADII = 65
  integer(c_int32_t), parameter, public :: KILN_PRECISION_U8 = 0, KILN_PRECISION_U16 = 1, &
                                           KILN_PRECISION_F16 = 2, KILN_PRECISION_F32 = 3
  integer, parameter, public :: KILN_OK = 0, KILN_ERROR_INVALID_ARGUMENT = 1

  ! Mirrors struct kiln_view (kiln.h).
  type, bind(C), public :: kiln_view
    integer(c_int32_t) :: id
    integer(c_int32_t) :: projection
    integer(c_int32_t) :: width, height
    integer(c_int32_t) :: precision
    real(c_double) :: eye(3), look_at(3), up(3)
    real(c_double) :: vertical_fov_degrees
    real(c_double) :: ortho_height
    real(c_double) :: step
    real(c_double) :: opacity_unit_length
    real(c_double) :: near_distance, far_distance
    real(c_double) :: clip_lo(3), clip_hi(3)
    real(c_double) :: early_termination
    real(c_float) :: background(4)
    integer(c_int32_t) :: half_space_count    ! keeps dot(normal, p - point) >= 0 for each
    integer(c_int32_t) :: shell_count         ! 0, or >= 2 radii: layer i is r_i <= |p - centre| < r_i+1
    real(c_double) :: half_space_normal(3, KILN_MAX_HALF_SPACES)
    real(c_double) :: half_space_point(3, KILN_MAX_HALF_SPACES)
    real(c_double) :: sphere_centre(3)
    real(c_double) :: sphere_inner, sphere_outer
    real(c_double) :: shell_radii(KILN_MAX_SHELL_RADII)
    character(kind=c_char) :: name(64)
    character(kind=c_char) :: renderer(32)
    character(kind=c_char) :: output_pattern(128)
  end type

  ! Mirrors struct kiln_brick (kiln.h). size excludes ghosts.
  type, bind(C), public :: kiln_brick
    integer(c_int32_t) :: id
    integer(c_int32_t) :: size(3)
    integer(c_int32_t) :: ghost_width
    integer(c_int32_t) :: amr_factor
    integer(c_int64_t) :: cell_origin(3)
    real(c_double) :: grid_origin(3)
    real(c_double) :: cell_size(3)
  end type

  public :: kiln_view_init, kiln_view_set_name, kiln_view_set_output_pattern
  public :: kiln_brick_init, kiln_open, kiln_open_team, kiln_begin_dump, kiln_end_dump, &
            kiln_flush, kiln_close, kiln_render, kiln_render_color, kiln_last_error

  interface kiln_render
    module procedure render_char, render_int8, render_real
  end interface

  interface
    subroutine c_view_defaults(view) bind(C, name="kiln_view_defaults")
      import :: kiln_view
      type(kiln_view), intent(out) :: view
    end subroutine
    subroutine c_brick_defaults(brick) bind(C, name="kiln_brick_defaults")
      import :: kiln_brick
      type(kiln_brick), intent(out) :: brick
    end subroutine
    integer(c_int) function c_open(session, root, index, count, threads) bind(C, name="kiln_open")
      import :: c_ptr, c_char, c_int32_t, c_int
      type(c_ptr), intent(out) :: session
      character(kind=c_char), intent(in) :: root(*)
      integer(c_int32_t), value :: index, count, threads
    end function
    integer(c_int) function c_open_team(session, root, comm, team_size, threads) bind(C, name="kiln_open_team")
      import :: c_ptr, c_char, c_int32_t, c_int64_t, c_int
      type(c_ptr), intent(out) :: session
      character(kind=c_char), intent(in) :: root(*)
      integer(c_int64_t), value :: comm
      integer(c_int32_t), value :: team_size, threads
    end function
    integer(c_int) function c_begin_dump(session, dump) bind(C, name="kiln_begin_dump")
      import :: c_ptr, c_int64_t, c_int
      type(c_ptr), value :: session
      integer(c_int64_t), value :: dump
    end function
    integer(c_int) function c_render_u8(session, view, brick, cells, table) bind(C, name="kiln_render_u8")
      import :: c_ptr, c_int, c_float, kiln_view, kiln_brick
      type(c_ptr), value :: session
      type(kiln_view), intent(in) :: view
      type(kiln_brick), intent(in) :: brick
      type(c_ptr), value :: cells
      real(c_float), intent(in) :: table(*)
    end function
    integer(c_int) function c_render_f32(session, view, brick, cells, vmin, vmax, n, points) &
        bind(C, name="kiln_render_f32")
      import :: c_ptr, c_int, c_int32_t, c_float, kiln_view, kiln_brick
      type(c_ptr), value :: session
      type(kiln_view), intent(in) :: view
      type(kiln_brick), intent(in) :: brick
      type(c_ptr), value :: cells
      real(c_float), value :: vmin, vmax
      integer(c_int32_t), value :: n
      real(c_float), intent(in) :: points(*)
    end function
    integer(c_int) function c_render_rgb8(session, view, brick, cells, opacity) bind(C, name="kiln_render_rgb8")
      import :: c_ptr, c_int, c_float, kiln_view, kiln_brick
      type(c_ptr), value :: session
      type(kiln_view), intent(in) :: view
      type(kiln_brick), intent(in) :: brick
      type(c_ptr), value :: cells
      real(c_float), value :: opacity
    end function
    integer(c_int) function c_render_rgba8(session, view, brick, cells) bind(C, name="kiln_render_rgba8")
      import :: c_ptr, c_int, kiln_view, kiln_brick
      type(c_ptr), value :: session
      type(kiln_view), intent(in) :: view
      type(kiln_brick), intent(in) :: brick
      type(c_ptr), value :: cells
    end function
    integer(c_int) function c_end_dump(session) bind(C, name="kiln_end_dump")
      import :: c_ptr, c_int
      type(c_ptr), value :: session
    end function
    integer(c_int) function c_flush(session) bind(C, name="kiln_flush")
      import :: c_ptr, c_int
      type(c_ptr), value :: session
    end function
    integer(c_int) function c_close(session) bind(C, name="kiln_close")
      import :: c_ptr, c_int
      type(c_ptr), value :: session
    end function
    type(c_ptr) function c_last_error() bind(C, name="kiln_last_error")
      import :: c_ptr
    end function
    subroutine c_report(message) bind(C, name="kiln_fortran_report")
      import :: c_char
      character(kind=c_char), intent(in) :: message(*)
    end subroutine
    integer(c_size_t) function c_strlen(s) bind(C, name="strlen")
      import :: c_ptr, c_size_t
      type(c_ptr), value :: s
    end function
  end interface

contains

  ! Defaults for every field; name (optional) names the output images.
  subroutine kiln_view_init(view, name)
    type(kiln_view), intent(out) :: view
    character(*), intent(in), optional :: name
    call c_view_defaults(view)
    if (present(name)) call kiln_view_set_name(view, name)
  end subroutine

  ! Output images are NAME.NNNNNN.png (at most 63 characters).
  subroutine kiln_view_set_name(view, name)
    type(kiln_view), intent(inout) :: view
    character(*), intent(in) :: name
    call copy_to_c(name, view%name)
  end subroutine

  ! Image names without extension: {view}, {dump}, {layer} and subfolders (at most 127 characters).
  subroutine kiln_view_set_output_pattern(view, pattern)
    type(kiln_view), intent(inout) :: view
    character(*), intent(in) :: pattern
    call copy_to_c(pattern, view%output_pattern)
  end subroutine

  ! A Fortran string into a NUL-terminated C char array, cut to fit.
  subroutine copy_to_c(text, buffer)
    character(*), intent(in) :: text
    character(kind=c_char), intent(out) :: buffer(:)
    integer :: i
    buffer = c_null_char
    do i = 1, min(len_trim(text), size(buffer) - 1)
      buffer(i) = text(i:i)
    end do
  end subroutine

  subroutine kiln_brick_init(brick)
    type(kiln_brick), intent(out) :: brick
    call c_brick_defaults(brick)
  end subroutine

  function c_string(text) result(s)
    character(*), intent(in) :: text
    character(kind=c_char) :: s(len_trim(text) + 1)
    integer :: i
    do i = 1, len_trim(text)
      s(i) = text(i:i)
    end do
    s(len_trim(text) + 1) = c_null_char
  end function

  subroutine set(ierr, status)
    integer, intent(out), optional :: ierr
    integer(c_int), intent(in) :: status
    if (present(ierr)) ierr = int(status)
  end subroutine

  subroutine fail(ierr, message)
    integer, intent(out), optional :: ierr
    character(*), intent(in) :: message
    call c_report(c_string(message))
    if (present(ierr)) ierr = KILN_ERROR_INVALID_ARGUMENT
  end subroutine

  ! True (and the error set) when the array does not have the brick's extents.
  logical function wrong_shape(brick, extents, ierr)
    type(kiln_brick), intent(in) :: brick
    integer, intent(in) :: extents(3)
    integer, intent(out), optional :: ierr
    character(160) :: message
    wrong_shape = any(extents /= brick%size + 2 * brick%ghost_width)
    if (.not. wrong_shape) return
    write (message, '(a,i0,a,3(i0,1x),a,3(i0,1x),a)') 'kiln_render: brick ', brick%id, ': cell array is ', &
      extents, 'cells; expected size + 2 * ghost_width = ', brick%size + 2 * brick%ghost_width, 'per axis'
    call fail(ierr, trim(message))
  end function

  subroutine kiln_open(session, dump_root, writer_index, writer_count, threads, ierr)
    type(c_ptr), intent(out) :: session
    character(*), intent(in) :: dump_root
    integer, intent(in) :: writer_index, writer_count, threads
    integer, intent(out), optional :: ierr
    call set(ierr, c_open(session, c_string(dump_root), int(writer_index, c_int32_t), &
                          int(writer_count, c_int32_t), int(threads, c_int32_t)))
  end subroutine

  ! comm: an MPI communicator handle (use mpi: integer; use mpi_f08: comm%MPI_VAL).
  subroutine kiln_open_team(session, dump_root, comm, team_size, threads, ierr)
    type(c_ptr), intent(out) :: session
    character(*), intent(in) :: dump_root
    integer, intent(in) :: comm, team_size, threads
    integer, intent(out), optional :: ierr
    call set(ierr, c_open_team(session, c_string(dump_root), int(comm, c_int64_t), int(team_size, c_int32_t), &
                               int(threads, c_int32_t)))
  end subroutine

  subroutine kiln_begin_dump(session, dump_number, ierr)
    type(c_ptr), intent(in) :: session
    integer, intent(in) :: dump_number
    integer, intent(out), optional :: ierr
    call set(ierr, c_begin_dump(session, int(dump_number, c_int64_t)))
  end subroutine

  subroutine render_char(session, view, brick, cells, color_table, ierr)
    type(c_ptr), intent(in) :: session
    type(kiln_view), intent(in) :: view
    type(kiln_brick), intent(in) :: brick
    character(kind=c_char), intent(in), target, contiguous :: cells(:, :, :)
    real(c_float), intent(in) :: color_table(4, 0:255)
    integer, intent(out), optional :: ierr
    if (wrong_shape(brick, shape(cells), ierr)) return
    call set(ierr, c_render_u8(session, view, brick, c_loc(cells), color_table))
  end subroutine

  subroutine render_int8(session, view, brick, cells, color_table, ierr)
    type(c_ptr), intent(in) :: session
    type(kiln_view), intent(in) :: view
    type(kiln_brick), intent(in) :: brick
    integer(int8), intent(in), target, contiguous :: cells(:, :, :)
    real(c_float), intent(in) :: color_table(4, 0:255)
    integer, intent(out), optional :: ierr
    if (wrong_shape(brick, shape(cells), ierr)) return
    call set(ierr, c_render_u8(session, view, brick, c_loc(cells), color_table))
  end subroutine

  subroutine render_real(session, view, brick, cells, value_min, value_max, points, ierr)
    type(c_ptr), intent(in) :: session
    type(kiln_view), intent(in) :: view
    type(kiln_brick), intent(in) :: brick
    real(c_float), intent(in), target, contiguous :: cells(:, :, :)
    real(c_float), intent(in) :: value_min, value_max
    real(c_float), intent(in) :: points(:, :)  ! (5, n): f, r, g, b, a
    integer, intent(out), optional :: ierr
    if (wrong_shape(brick, shape(cells), ierr)) return
    if (size(points, 1) /= 5) then
      call fail(ierr, 'kiln_render: transfer-function points must be real(4) points(5, n): f, r, g, b, a')
      return
    end if
    call set(ierr, c_render_f32(session, view, brick, c_loc(cells), value_min, value_max, &
                                int(size(points, 2), c_int32_t), points))
  end subroutine

  ! cells(3, ...) straight RGB with one opacity (default 1: opaque), or cells(4, ...) straight RGBA.
  subroutine kiln_render_color(session, view, brick, cells, ierr, opacity)
    type(c_ptr), intent(in) :: session
    type(kiln_view), intent(in) :: view
    type(kiln_brick), intent(in) :: brick
    integer(int8), intent(in), target, contiguous :: cells(:, :, :, :)
    integer, intent(out), optional :: ierr
    real(c_float), intent(in), optional :: opacity
    real(c_float) :: a
    integer :: extents(4)
    extents = shape(cells)
    if (wrong_shape(brick, extents(2:4), ierr)) return
    a = 1.0
    if (present(opacity)) a = opacity
    select case (size(cells, 1))
    case (3)
      call set(ierr, c_render_rgb8(session, view, brick, c_loc(cells), a))
    case (4)
      call set(ierr, c_render_rgba8(session, view, brick, c_loc(cells)))
    case default
      call fail(ierr, 'kiln_render_color: cells(3, ...) for RGB or cells(4, ...) for RGBA expected')
    end select
  end subroutine

  subroutine kiln_end_dump(session, ierr)
    type(c_ptr), intent(in) :: session
    integer, intent(out), optional :: ierr
    call set(ierr, c_end_dump(session))
  end subroutine

  subroutine kiln_flush(session, ierr)
    type(c_ptr), intent(in) :: session
    integer, intent(out), optional :: ierr
    call set(ierr, c_flush(session))
  end subroutine

  subroutine kiln_close(session, ierr)
    type(c_ptr), intent(inout) :: session
    integer, intent(out), optional :: ierr
    call set(ierr, c_close(session))
    session = c_null_ptr
  end subroutine

  ! The message of the last failed call on this thread.
  function kiln_last_error() result(message)
    character(:), allocatable :: message
    character(kind=c_char), pointer :: chars(:)
    type(c_ptr) :: p
    integer :: i, n
    p = c_last_error()
    n = int(c_strlen(p))
    call c_f_pointer(p, chars, [n])
    allocate (character(n) :: message)
    do i = 1, n
      message(i:i) = chars(i)
    end do
  end function

end module kiln
