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
! kiln_render accepts the arrays a solver already has: character(1) or
! integer(int8) cells with a color table real(4) ct(4, 0:255), real(4) or
! real(8) cells with a range and transfer-function points real(4) tf(5, n)
! (f, r, g, b, a), and kiln_render_color for 3- or 4-byte RGB/RGBA cells
! integer(int8) cells(3 or 4, :, :, :). Array extents must be
! brick%size + 2 * brick%ghost_width, or brick%size with
! brick%ghost_exchange = 1 (kiln fills the ghosts from the neighbours; the
! render calls are then collective). ierr is 0 on success; kiln_last_error()
! says what went wrong. Nothing here stops the program.
!
! The derived types mirror kiln.h's structs field for field; kiln_view_init
! and kiln_brick_init record their size (struct_size), so a program built
! with this module keeps working with a newer library (kiln.h's ABI policy).
! Views can also come from a views file (kiln_views_from_file) or from
! namelist groups (module kiln_namelist), without a rebuild.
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
  integer(c_int32_t), parameter, public :: KILN_TRILINEAR = 0, KILN_NEAREST = 1, KILN_CUBIC_BSPLINE = 2
  integer(c_int32_t), parameter, public :: KILN_POINT_SAMPLED = 0, KILN_PRE_INTEGRATED = 1
  integer(c_int32_t), parameter, public :: KILN_CELL_CENTRED = 0, KILN_NODE_CENTRED = 1
  integer, parameter, public :: KILN_OK = 0, KILN_ERROR_INVALID_ARGUMENT = 1, KILN_ERROR_IO = 2, &
                                KILN_ERROR_FORMAT = 3, KILN_ERROR_OUT_OF_MEMORY = 4, &
                                KILN_ERROR_UNSUPPORTED = 5, KILN_ERROR_INTERNAL = 6
  ! kiln.h's KILN_API_VERSION when this module was built.
  integer, parameter, public :: KILN_MODULE_API_VERSION = 3

  ! Mirrors struct kiln_view (kiln.h).
  type, bind(C), public :: kiln_view
    integer(c_int32_t) :: struct_size     ! set by kiln_view_init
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
    ! Accuracy and effects (API 2).
    integer(c_int32_t) :: reconstruction      ! KILN_TRILINEAR (default), KILN_NEAREST, KILN_CUBIC_BSPLINE
    integer(c_int32_t) :: opacity_correction  ! 1 (default): alphas corrected for the step
    integer(c_int32_t) :: shading             ! 1: gradient (Blinn-Phong) shading
    integer(c_int32_t) :: headlight           ! 1 (default): light along the ray; 0: from light_direction
    real(c_double) :: light_direction(3)
    real(c_float) :: ambient, diffuse, specular, shininess
    real(c_float) :: depth_cue                ! 0 (off) .. 1
    integer(c_int32_t) :: maximum_intensity   ! 1: the brightest value along each ray
    real(c_double) :: cue_near, cue_far
    real(c_double) :: highlight_width         ! > 0: half-space planes highlighted
    real(c_float) :: highlight(4)
    integer(c_int32_t) :: integration         ! API 3: KILN_POINT_SAMPLED (default), KILN_PRE_INTEGRATED
    real(c_double) :: max_error               ! API 3: 0 (default) or the error budget per pixel
  end type

  ! Mirrors struct kiln_brick (kiln.h). size excludes ghosts.
  type, bind(C), public :: kiln_brick
    integer(c_int32_t) :: struct_size      ! set by kiln_brick_init
    integer(c_int32_t) :: id
    integer(c_int32_t) :: size(3)
    integer(c_int32_t) :: ghost_width
    integer(c_int32_t) :: amr_factor
    integer(c_int64_t) :: cell_origin(3)   ! counted from 0 (the domain's first cell or node)
    real(c_double) :: grid_origin(3)
    real(c_double) :: cell_size(3)
    ! API 2.
    integer(c_int32_t) :: centering        ! KILN_CELL_CENTRED (default) or KILN_NODE_CENTRED
    integer(c_int32_t) :: ghost_exchange   ! 1: the array holds owned cells only; kiln exchanges ghosts
    integer(c_int64_t) :: domain_size(3)   ! cells (nodes) of the whole grid per axis; 0: unknown
    type(c_ptr) :: coordinates(3)          ! kiln_brick_set_coordinates; c_null_ptr: uniform
  end type

  public :: kiln_view_init, kiln_view_set_name, kiln_view_set_output_pattern
  public :: kiln_brick_init, kiln_brick_set_coordinates, kiln_open, kiln_open_team, kiln_begin_dump, &
            kiln_end_dump, kiln_flush, kiln_close, kiln_end_run, kiln_render, kiln_render_color, &
            kiln_views_from_file, kiln_last_error, kiln_version, kiln_api_version

  interface kiln_render
    module procedure render_char, render_int8, render_real, render_double
  end interface

  ! The setters with an ierr are added beside the first ones, not in place
  ! of them: a solver built against an older module keeps calling the same
  ! procedures (an optional argument added would move the hidden lengths).
  interface kiln_view_init
    module procedure kiln_view_init, view_init_with_status
  end interface
  interface kiln_view_set_name
    module procedure kiln_view_set_name, set_name_with_status
  end interface
  interface kiln_view_set_output_pattern
    module procedure kiln_view_set_output_pattern, set_output_pattern_with_status
  end interface
  interface kiln_brick_set_coordinates
    module procedure kiln_brick_set_coordinates, set_coordinates_with_status
  end interface

  interface
    subroutine c_view_defaults(view, size) bind(C, name="kiln_view_defaults_sized")
      import :: kiln_view, c_size_t
      type(kiln_view), intent(out) :: view
      integer(c_size_t), value :: size
    end subroutine
    subroutine c_brick_defaults(brick, size) bind(C, name="kiln_brick_defaults_sized")
      import :: kiln_brick, c_size_t
      type(kiln_brick), intent(out) :: brick
      integer(c_size_t), value :: size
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
    integer(c_int) function c_render_f64(session, view, brick, cells, vmin, vmax, n, points) &
        bind(C, name="kiln_render_f64")
      import :: c_ptr, c_int, c_int32_t, c_float, c_double, kiln_view, kiln_brick
      type(c_ptr), value :: session
      type(kiln_view), intent(in) :: view
      type(kiln_brick), intent(in) :: brick
      type(c_ptr), value :: cells
      real(c_double), value :: vmin, vmax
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
    integer(c_int) function c_end_run(root, last_dump) bind(C, name="kiln_end_run")
      import :: c_char, c_int64_t, c_int
      character(kind=c_char), intent(in) :: root(*)
      integer(c_int64_t), value :: last_dump
    end function
    integer(c_int) function c_views_from_file(path, lo, hi, cell, views, view_size, capacity, count) &
        bind(C, name="kiln_views_from_file_sized")
      import :: c_char, c_double, c_size_t, c_int32_t, c_int, kiln_view
      character(kind=c_char), intent(in) :: path(*)
      real(c_double), intent(in) :: lo(3), hi(3)
      real(c_double), value :: cell
      type(kiln_view), intent(inout) :: views(*)
      integer(c_size_t), value :: view_size
      integer(c_int32_t), value :: capacity
      integer(c_int32_t), intent(out) :: count
    end function
    type(c_ptr) function c_version() bind(C, name="kiln_version")
      import :: c_ptr
    end function
    integer(c_int32_t) function c_api_version() bind(C, name="kiln_api_version")
      import :: c_int32_t
    end function
    type(c_ptr) function c_last_error() bind(C, name="kiln_last_error")
      import :: c_ptr
    end function
    subroutine c_report(message) bind(C, name="kiln_fortran_report")
      import :: c_char
      character(kind=c_char), intent(in) :: message(*)
    end subroutine
    integer(c_int) function c_refuse_render(session, view, brick, message) bind(C, name="kiln_fortran_refuse_render")
      import :: c_ptr, c_char, c_int, kiln_view, kiln_brick
      type(c_ptr), value :: session
      type(kiln_view), intent(in) :: view
      type(kiln_brick), intent(in) :: brick
      character(kind=c_char), intent(in) :: message(*)
    end function
    integer(c_size_t) function c_strlen(s) bind(C, name="strlen")
      import :: c_ptr, c_size_t
      type(c_ptr), value :: s
    end function
  end interface

contains

  ! Defaults for every field; name (optional) names the output images (see
  ! kiln_view_set_name for one too long).
  subroutine kiln_view_init(view, name)
    type(kiln_view), intent(out) :: view
    character(*), intent(in), optional :: name
    call c_view_defaults(view, c_sizeof(view))
    if (present(name)) call kiln_view_set_name(view, name)
  end subroutine

  subroutine view_init_with_status(view, name, ierr)
    type(kiln_view), intent(out) :: view
    character(*), intent(in) :: name
    integer, intent(out) :: ierr
    call c_view_defaults(view, c_sizeof(view))
    call set_name_with_status(view, name, ierr)
  end subroutine

  ! Output images are NAME.NNNNNN.png (at most 63 characters). A longer name
  ! is refused, not cut: with ierr, ierr /= 0 and the view keeps its name;
  ! without, the name is left empty, so the view's first render is refused
  ! instead of writing under another name (kiln_last_error() says why).
  subroutine kiln_view_set_name(view, name)
    type(kiln_view), intent(inout) :: view
    character(*), intent(in) :: name
    integer :: status
    call copy_to_c(name, 'kiln_view_set_name', view%name, status)
    if (status /= KILN_OK) view%name = c_null_char
  end subroutine

  subroutine set_name_with_status(view, name, ierr)
    type(kiln_view), intent(inout) :: view
    character(*), intent(in) :: name
    integer, intent(out) :: ierr
    call copy_to_c(name, 'kiln_view_set_name', view%name, ierr)
  end subroutine

  ! Image names without extension: {view}, {dump}, {layer} and subfolders
  ! (at most 127 characters). A longer pattern is refused and the view keeps
  ! the one it had (the default names images after the view, so nothing is
  ! overwritten); kiln_last_error() says why, and ierr /= 0 where given.
  subroutine kiln_view_set_output_pattern(view, pattern)
    type(kiln_view), intent(inout) :: view
    character(*), intent(in) :: pattern
    call copy_to_c(pattern, 'kiln_view_set_output_pattern', view%output_pattern)
  end subroutine

  subroutine set_output_pattern_with_status(view, pattern, ierr)
    type(kiln_view), intent(inout) :: view
    character(*), intent(in) :: pattern
    integer, intent(out) :: ierr
    call copy_to_c(pattern, 'kiln_view_set_output_pattern', view%output_pattern, ierr)
  end subroutine

  ! A Fortran string into a NUL-terminated C char array; one that does not
  ! fit is refused (a cut pattern could lose its {dump}), the array unchanged.
  subroutine copy_to_c(text, what, buffer, ierr)
    character(*), intent(in) :: text, what
    character(kind=c_char), intent(inout) :: buffer(:)
    integer, intent(out), optional :: ierr
    character(160) :: message
    integer :: i
    if (present(ierr)) ierr = KILN_OK
    if (len_trim(text) > size(buffer) - 1) then
      write (message, '(a,a,i0,a,i0)') what, ': ', len_trim(text), ' characters; expected at most ', size(buffer) - 1
      call fail(ierr, trim(message))
      return
    end if
    buffer = c_null_char
    do i = 1, len_trim(text)
      buffer(i) = text(i:i)
    end do
  end subroutine

  subroutine kiln_brick_init(brick)
    type(kiln_brick), intent(out) :: brick
    call c_brick_defaults(brick, c_sizeof(brick))
  end subroutine

  ! A stretched axis: the positions of the array's cell faces (size + 2 *
  ! ghost_width + 1 values; node-centred: the nodes, size + 2 * ghost_width;
  ! with ghost_exchange the owned ones only: size + 1, or size). kiln keeps a
  ! pointer: `values` must be a target that lives as long as the render calls.
  ! An axis outside 1..3 is refused as a name too long is, and so is a
  ! non-contiguous section (c(1, :)): kiln would keep the address of a
  ! temporary copy, gone when the call returns.
  subroutine kiln_brick_set_coordinates(brick, axis, values)
    type(kiln_brick), intent(inout) :: brick
    integer, intent(in) :: axis
    real(c_double), intent(in), target :: values(:)
    integer :: status
    call set_coordinates_with_status(brick, axis, values, status)
  end subroutine

  subroutine set_coordinates_with_status(brick, axis, values, ierr)
    type(kiln_brick), intent(inout) :: brick
    integer, intent(in) :: axis
    real(c_double), intent(in), target :: values(:)
    integer, intent(out) :: ierr
    character(120) :: message
    ierr = KILN_OK
    if (axis < 1 .or. axis > 3) then
      write (message, '(a,i0,a)') 'kiln_brick_set_coordinates: axis ', axis, '; expected 1, 2 or 3'
      call fail(ierr, trim(message))
      return
    end if
    if (.not. is_contiguous(values)) then
      write (message, '(a,i0,a)') 'kiln_brick_set_coordinates: axis ', axis, &
        ': the values are not contiguous; expected an array kiln can keep pointing at'
      call fail(ierr, trim(message))
      return
    end if
    brick%coordinates(axis) = c_loc(values)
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

  ! A render call refused here (an array of the wrong shape) goes to the C
  ! library as a refusal, so the dump records the view's loss and a ghost
  ! exchange is not left waiting for this member.
  subroutine refuse_render(session, view, brick, message, ierr)
    type(c_ptr), intent(in) :: session
    type(kiln_view), intent(in) :: view
    type(kiln_brick), intent(in) :: brick
    character(*), intent(in) :: message
    integer, intent(out), optional :: ierr
    call set(ierr, c_refuse_render(session, view, brick, c_string(message)))
  end subroutine

  ! True (and the call refused) when the array does not have the brick's extents.
  logical function wrong_shape(session, view, brick, extents, ierr)
    type(c_ptr), intent(in) :: session
    type(kiln_view), intent(in) :: view
    type(kiln_brick), intent(in) :: brick
    integer, intent(in) :: extents(3)
    integer, intent(out), optional :: ierr
    character(160) :: message
    integer :: expected(3)
    if (brick%ghost_exchange == 1) then
      expected = brick%size
    else
      expected = brick%size + 2 * brick%ghost_width
    end if
    wrong_shape = any(extents /= expected)
    if (.not. wrong_shape) return
    if (brick%ghost_exchange == 1) then
      write (message, '(a,3(i0,1x),a,3(i0,1x),a)') 'cell array is ', &
        extents, 'cells; expected size (ghost_exchange: owned cells only) = ', expected, 'per axis'
    else
      write (message, '(a,3(i0,1x),a,3(i0,1x),a)') 'cell array is ', &
        extents, 'cells; expected size + 2 * ghost_width = ', expected, 'per axis'
    end if
    call refuse_render(session, view, brick, trim(message), ierr)
  end function

  subroutine kiln_open(session, dump_root, writer_index, writer_count, threads, ierr)
    type(c_ptr), intent(out) :: session
    character(*), intent(in) :: dump_root
    integer, intent(in) :: writer_index, writer_count, threads
    integer, intent(out), optional :: ierr
    character(120) :: message
    if (writer_index < 0 .or. writer_count < 1) then  ! C takes them unsigned: -1 would read as 4294967295
      session = c_null_ptr
      write (message, '(a,i0,a,i0,a)') 'kiln_open: writer ', writer_index, ' of ', writer_count, &
        '; expected 0 <= writer_index < writer_count'
      call fail(ierr, trim(message))
      return
    end if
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
    character(80) :: message
    if (dump_number < 0) then  ! C takes it unsigned
      write (message, '(a,i0,a)') 'kiln_begin_dump: dump number ', dump_number, '; expected >= 0'
      call fail(ierr, trim(message))
      return
    end if
    call set(ierr, c_begin_dump(session, int(dump_number, c_int64_t)))
  end subroutine

  subroutine render_char(session, view, brick, cells, color_table, ierr)
    type(c_ptr), intent(in) :: session
    type(kiln_view), intent(in) :: view
    type(kiln_brick), intent(in) :: brick
    character(kind=c_char), intent(in), target, contiguous :: cells(:, :, :)
    real(c_float), intent(in) :: color_table(4, 0:255)
    integer, intent(out), optional :: ierr
    if (wrong_shape(session, view, brick, shape(cells), ierr)) return
    call set(ierr, c_render_u8(session, view, brick, c_loc(cells), color_table))
  end subroutine

  subroutine render_int8(session, view, brick, cells, color_table, ierr)
    type(c_ptr), intent(in) :: session
    type(kiln_view), intent(in) :: view
    type(kiln_brick), intent(in) :: brick
    integer(int8), intent(in), target, contiguous :: cells(:, :, :)
    real(c_float), intent(in) :: color_table(4, 0:255)
    integer, intent(out), optional :: ierr
    if (wrong_shape(session, view, brick, shape(cells), ierr)) return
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
    if (wrong_shape(session, view, brick, shape(cells), ierr)) return
    if (size(points, 1) /= 5) then
      call refuse_render(session, view, brick, 'transfer-function points must be real(4) points(5, n): f, r, g, b, a', &
                         ierr)
      return
    end if
    call set(ierr, c_render_f32(session, view, brick, c_loc(cells), value_min, value_max, &
                                int(size(points, 2), c_int32_t), points))
  end subroutine

  subroutine render_double(session, view, brick, cells, value_min, value_max, points, ierr)
    type(c_ptr), intent(in) :: session
    type(kiln_view), intent(in) :: view
    type(kiln_brick), intent(in) :: brick
    real(c_double), intent(in), target, contiguous :: cells(:, :, :)
    real(c_double), intent(in) :: value_min, value_max
    real(c_float), intent(in) :: points(:, :)  ! (5, n): f, r, g, b, a
    integer, intent(out), optional :: ierr
    if (wrong_shape(session, view, brick, shape(cells), ierr)) return
    if (size(points, 1) /= 5) then
      call refuse_render(session, view, brick, 'transfer-function points must be real(4) points(5, n): f, r, g, b, a', &
                         ierr)
      return
    end if
    call set(ierr, c_render_f64(session, view, brick, c_loc(cells), value_min, value_max, &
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
    if (wrong_shape(session, view, brick, extents(2:4), ierr)) return
    a = 1.0
    if (present(opacity)) a = opacity
    select case (size(cells, 1))
    case (3)
      call set(ierr, c_render_rgb8(session, view, brick, c_loc(cells), a))
    case (4)
      call set(ierr, c_render_rgba8(session, view, brick, c_loc(cells)))
    case default
      call refuse_render(session, view, brick, 'cells(3, ...) for RGB or cells(4, ...) for RGBA expected', ierr)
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

  ! Writes DUMP_ROOT/run.end holding last_dump, so `kiln finish --follow`
  ! stops once every step up to it is finished. Once, after every session is closed.
  subroutine kiln_end_run(dump_root, last_dump, ierr)
    character(*), intent(in) :: dump_root
    integer, intent(in) :: last_dump
    integer, intent(out), optional :: ierr
    character(80) :: message
    if (last_dump < 0) then  ! C takes it unsigned
      write (message, '(a,i0,a)') 'kiln_end_run: last dump ', last_dump, '; expected >= 0'
      call fail(ierr, trim(message))
      return
    end if
    call set(ierr, c_end_run(c_string(dump_root), int(last_dump, c_int64_t)))
  end subroutine

  ! Views from a views file (TOML; README "Views file"): positions are
  ! fractions of the domain box [domain_lo, domain_hi], steps in units of
  ! cell. Fills views(1:count); an error when the file holds more than size(views).
  subroutine kiln_views_from_file(path, domain_lo, domain_hi, cell, views, count, ierr)
    character(*), intent(in) :: path
    real(c_double), intent(in) :: domain_lo(3), domain_hi(3), cell
    type(kiln_view), intent(inout) :: views(:)
    integer, intent(out) :: count
    integer, intent(out), optional :: ierr
    integer(c_int32_t) :: n
    type(kiln_view) :: probe
    call set(ierr, c_views_from_file(c_string(path), domain_lo, domain_hi, cell, views, c_sizeof(probe), &
                                     int(size(views), c_int32_t), n))
    count = int(n)
  end subroutine

  ! The library's version ("0.1.0") and kiln.h API version (KILN_MODULE_API_VERSION or newer).
  function kiln_version() result(version)
    character(:), allocatable :: version
    version = from_c(c_version())
  end function

  integer function kiln_api_version()
    kiln_api_version = int(c_api_version())
  end function

  ! The message of the last failed call on this thread.
  function kiln_last_error() result(message)
    character(:), allocatable :: message
    message = from_c(c_last_error())
  end function

  function from_c(p) result(message)
    type(c_ptr), intent(in) :: p
    character(:), allocatable :: message
    character(kind=c_char), pointer :: chars(:)
    integer :: i, n
    n = int(c_strlen(p))
    call c_f_pointer(p, chars, [n])
    allocate (character(n) :: message)
    do i = 1, n
      message(i:i) = chars(i)
    end do
  end function

end module kiln
