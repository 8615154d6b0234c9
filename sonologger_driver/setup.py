from setuptools import find_packages, setup

package_name = 'sonologger_driver'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml', 'README.md']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='RUS stack maintainers',
    maintainer_email='maintainers@rus-stack.invalid',
    description='Sonologger: probe-clamped 6-axis IMU board over serial and ultrasound frames, '
                'both stamped on one host clock.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'sonologger_driver = sonologger_driver.node:main',
            'sonologger_board_emulator = sonologger_driver.board_emulator:main',
        ],
    },
)
