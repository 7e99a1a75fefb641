! SPDX-License-Identifier: Apache-2.0
! The Fortran module, tested from Fortran: the array kinds a solver has
! (character(1), integer(int8), real(4), real(8), RGB/RGBA bytes) render and
! write, owned-only arrays with ghost exchange too; the derived types have
! the C structs' sizes; views come from a views file and from namelist
! groups; a wrongly shaped array or bad argument gives ierr /= 0 and a message.
program fortran_api_test
  use kiln
  use kiln_namelist
  use, intrinsic :: iso_c_binding, only: c_ptr, c_null_ptr, c_null_char, c_float, c_double, c_char, c_size_t, c_int32_t, c_sizeof
  use, intrinsic :: iso_fortran_env, only: int8
  implicit none
  interface
    integer(c_size_t) function c_struct_size(which) bind(C, name="kiln_fortran_struct_size")
      import :: c_size_t, c_int32_t
      integer(c_int32_t), value :: which
    end function
  end interface
  type(c_ptr) :: s
  type(kiln_view) :: view, listed(4), probe
  type(kiln_brick) :: brick, owned
  real(c_float) :: density(10, 10, 10), table(4, 0:255), tf(5, 2), wrong(9, 10, 10), inner(8, 8, 8)
  real(c_double) :: pressure(10, 10, 10), coordinates(11)
  integer :: unit, count
  character(kind=c_char) :: bytes(10, 10, 10)
  integer(int8) :: scaled(10, 10, 10), rgb(3, 10, 10, 10), rgba(4, 10, 10, 10)
  integer :: ierr, failures, i
  character(len=256) :: root

  failures = 0
  call get_command_argument(1, root)
  call kiln_view_init(view, 'fortran')
  call expect(c_sizeof(view) == c_struct_size(0_c_int32_t), 'type(kiln_view) has the size of struct kiln_view')
  call expect(view%struct_size == c_sizeof(view), 'kiln_view_init sets struct_size')
  call expect(kiln_api_version() == KILN_MODULE_API_VERSION, 'the module was built with the library''s kiln.h')
  call expect(len(kiln_version()) > 0, 'version')
  view%width = 16; view%height = 16
  view%eye = [0.5d0, -3d0, 0.5d0]; view%look_at = 0.5d0
  view%step = 1d0 / 16; view%opacity_unit_length = 1d0 / 8
  call kiln_brick_init(brick)
  call expect(c_sizeof(brick) == c_struct_size(1_c_int32_t), 'type(kiln_brick) has the size of struct kiln_brick')
  brick%size = 8; brick%cell_size = 1d0 / 8
  owned = brick
  owned%ghost_exchange = 1
  pressure = 1000d0; inner = 0.5
  density = 0.5; bytes = char(128); scaled = 100_int8; rgb = 90_int8; rgba = 60_int8
  do i = 0, 255
    table(:, i) = [1.0, 0.5, 0.25, i / 255.0]
  end do
  tf = reshape([0.0, 1.0, 1.0, 1.0, 0.0, 1.0, 1.0, 0.5, 0.0, 0.5], [5, 2])

  call kiln_open(s, trim(root), -1, 4, 1, ierr)
  call expect(ierr /= 0 .and. index(kiln_last_error(), 'writer -1 of 4') > 0, 'a negative writer index')
  call kiln_open(s, trim(root), 0, 1, 1, ierr); call expect(ierr == 0, 'open')
  call kiln_begin_dump(s, 3, ierr); call expect(ierr == 0, 'begin')
  call kiln_render(s, view, brick, density, 0.0, 1.0, tf, ierr); call expect(ierr == 0, 'real(4) cells')
  view%id = 1; call kiln_view_set_name(view, 'bytes')
  call kiln_render(s, view, brick, bytes, table, ierr); call expect(ierr == 0, 'character(1) cells')
  view%id = 2; call kiln_view_set_name(view, 'int8')
  call kiln_render(s, view, brick, scaled, table, ierr); call expect(ierr == 0, 'integer(int8) cells')
  view%id = 3; call kiln_view_set_name(view, 'rgb')
  call kiln_render_color(s, view, brick, rgb, ierr, opacity=0.5); call expect(ierr == 0, 'RGB cells')
  view%id = 4; call kiln_view_set_name(view, 'rgba')
  call kiln_render_color(s, view, brick, rgba, ierr); call expect(ierr == 0, 'RGBA cells')
  view%id = 5; call kiln_view_set_name(view, 'double')
  call kiln_render(s, view, brick, pressure, 990d0, 1010d0, tf, ierr); call expect(ierr == 0, 'real(8) cells')
  view%id = 6; call kiln_view_set_name(view, 'owned')
  call kiln_render(s, view, owned, inner, 0.0, 1.0, tf, ierr); call expect(ierr == 0, 'owned cells, ghost exchange')
  call kiln_render(s, view, owned, density, 0.0, 1.0, tf, ierr)
  call expect(ierr /= 0 .and. index(kiln_last_error(), 'owned cells only') > 0, 'ghost exchange shape')

  ! Bad input: an error and a message, the program goes on.
  call kiln_render(s, view, brick, wrong, 0.0, 1.0, tf, ierr)
  ! Refused through the C library (which names the view and brick), so the
  ! dump records the loss and a ghost exchange does not wait for this call.
  call expect(ierr /= 0 .and. index(kiln_last_error(), "view 6 'owned', brick 0: cell array is 9 10 10") > 0, &
              'wrong shape')
  call kiln_view_set_name(view, repeat('x', 70), ierr)
  call expect(ierr == KILN_ERROR_INVALID_ARGUMENT .and. &
              index(kiln_last_error(), 'kiln_view_set_name: 70 characters; expected at most 63') > 0, 'a name too long')
  call expect(view%name(1) == 'o', 'kept its name')
  call kiln_view_set_name(view, repeat('y', 70))
  call expect(index(kiln_last_error(), '70 characters') > 0 .and. view%name(1) == c_null_char, &
              'without ierr, left without a name (its render is refused)')
  call kiln_view_init(probe, repeat('z', 64), ierr)
  call expect(ierr /= 0 .and. index(kiln_last_error(), '64 characters') > 0, 'kiln_view_init with a name too long')
  call kiln_view_set_name(view, 'owned')
  call kiln_brick_set_coordinates(owned, 4, coordinates, ierr)
  call expect(ierr /= 0 .and. index(kiln_last_error(), 'axis 4; expected 1, 2 or 3') > 0, 'a fourth axis')
  call kiln_brick_set_coordinates(owned, 1, coordinates(1:11:2), ierr)
  call expect(ierr /= 0 .and. index(kiln_last_error(), 'not contiguous') > 0, 'a strided section')
  call kiln_brick_set_coordinates(owned, 1, coordinates, ierr)
  call expect(ierr == 0, 'a whole array')
  owned%coordinates(1) = c_null_ptr
  view%step = 0d0
  call kiln_render(s, view, brick, density, 0.0, 1.0, tf, ierr)
  call expect(ierr == KILN_ERROR_INVALID_ARGUMENT .and. index(kiln_last_error(), 'step 0') > 0, 'step 0')
  call kiln_end_dump(s, ierr); call expect(ierr == 0, 'end')
  call kiln_begin_dump(s, -1, ierr)
  call expect(ierr /= 0 .and. index(kiln_last_error(), 'dump number -1; expected >= 0') > 0, 'a negative dump number')
  call kiln_close(s, ierr); call expect(ierr == 0, 'close')
  call kiln_end_run(trim(root), 3, ierr); call expect(ierr == 0, 'end run')

  ! Views from a views file and from namelist groups.
  open (newunit=unit, file=trim(root) // '/views.toml', status='replace', action='write')
  write (unit, '(a)') '[[view]]', 'name = "side"', 'width = 320', '[[view]]', 'name = "top"', &
    'projection = "orthographic"'
  close (unit)
  call kiln_views_from_file(trim(root) // '/views.toml', [0d0, 0d0, 0d0], [1d0, 1d0, 1d0], 0.01d0, listed, count, ierr)
  call expect(ierr == 0 .and. count == 2, 'views file')
  call expect(listed(1)%width == 320 .and. listed(2)%projection == KILN_ORTHOGRAPHIC, 'views file fields')
  open (newunit=unit, file=trim(root) // '/views.nml', status='replace', action='write')
  write (unit, '(a)') "&kiln_view name = 'side', width = 320, eye = 0.5, -2.0, 0.6, shading = .true.,", &
    "  reconstruction = 'cubic-bspline', shell_radii = 0.1, 0.2, 0.3, integration = 'pre-integrated', max_error = 0.002 /", &
    "&kiln_view name = 'top', projection = 'orthographic', ortho_height = 1.5 /"
  close (unit)
  call kiln_read_view_namelists(trim(root) // '/views.nml', listed, count, ierr)
  call expect(ierr == 0 .and. count == 2, 'namelist groups')
  call expect(listed(1)%width == 320 .and. listed(1)%shading == 1 .and. listed(1)%eye(2) == -2d0, 'namelist fields')
  call expect(listed(1)%reconstruction == KILN_CUBIC_BSPLINE .and. listed(1)%shell_count == 3, 'namelist words, radii')
  call expect(listed(1)%integration == KILN_PRE_INTEGRATED .and. listed(1)%max_error == 0.002d0, &
              'namelist integration and error budget')
  call expect(listed(2)%projection == KILN_ORTHOGRAPHIC .and. listed(2)%id == 1 .and. &
              listed(2)%ortho_height == 1.5d0 .and. listed(2)%shading == 0, 'second group keeps defaults')
  open (newunit=unit, file=trim(root) // '/views.nml', status='replace', action='write')
  write (unit, '(a)') "&kiln_view name = 'a' /", "&kiln_view projection = 'fisheye' /"
  close (unit)
  call kiln_read_view_namelists(trim(root) // '/views.nml', listed, count, ierr)
  call expect(ierr /= 0 .and. index(kiln_last_error(), 'views.nml: &kiln_view group 2') > 0 .and. &
              index(kiln_last_error(), 'fisheye') > 0, 'bad namelist group named')
  ! Each group is checked as it is read, and the list-valued fields are
  ! taken as written: none of these used to fail before the first render,
  ! or at all.
  call namelist_refused("&kiln_view name = 'a' /" // new_line('a') // "&kiln_view name = 'b', step = 0 /", &
                        "views.nml: &kiln_view group 2: view 1 'b': step 0", 'a bad value named by group and view')
  call namelist_refused("&kiln_view shell_radii(2) = 0.3 /", 'shell_radii(2) is set but shell_radii(1) is not', &
                        'a radius after an unset one')
  call namelist_refused("&kiln_view shell_radii = 0.2, -0.1 /", 'radius', 'a negative radius is checked, not an end')
  call namelist_refused("&kiln_view half_space_point = 0, 0, 0.5 /", 'half_space_normal(:, 1)', &
                        'a half-space point without its normal')
  call namelist_refused("&kiln_view name = '" // repeat('n', 70) // "' /", 'name has 70 characters; expected at most 63', &
                        'a name too long for kiln_view')
  call write_namelist("&kiln_view half_space_normal = 0, 0, 1, half_space_point = 0, 0, 0.5, shell_radii = 0.2, 0.4 /")
  call kiln_read_view_namelists(trim(root) // '/views.nml', listed, count, ierr)
  call expect(ierr == 0 .and. count == 1 .and. listed(1)%half_space_count == 1 .and. listed(1)%shell_count == 2 .and. &
              listed(1)%half_space_point(3, 1) == 0.5d0, 'a half-space and two radii')

  if (failures > 0) then
    print '(a,i0,a)', 'fortran_api_test: FAILED (', failures, ' failures)'
    error stop 1
  end if
  print '(a)', 'fortran_api_test: passed'

contains

  subroutine write_namelist(text)
    character(*), intent(in) :: text
    integer :: u
    open (newunit=u, file=trim(root) // '/views.nml', status='replace', action='write')
    write (u, '(a)') text
    close (u)
  end subroutine

  ! Reading `text` as views.nml fails, with `expected` in the message.
  subroutine namelist_refused(text, expected, what)
    character(*), intent(in) :: text, expected, what
    integer :: status
    call write_namelist(text)
    call kiln_read_view_namelists(trim(root) // '/views.nml', listed, count, status)
    call expect(status == KILN_ERROR_INVALID_ARGUMENT .and. index(kiln_last_error(), expected) > 0, what)
  end subroutine

  subroutine expect(ok, what)
    logical, intent(in) :: ok
    character(*), intent(in) :: what
    if (.not. ok) then
      print '(a,a,a,a)', 'fortran_api_test: ', what, ' failed: ', kiln_last_error()
      failures = failures + 1
    end if
  end subroutine

end program fortran_api_test
