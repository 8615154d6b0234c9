from setuptools import find_packages, setup

package_name = 'us_perception'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['models/*']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/models', ['us_perception/models/unet_bladder.onnx',
                                               'us_perception/models/unet_bladder.pt',
                                               'us_perception/models/MODEL_CARD.md']),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='RUS stack maintainers',
    maintainer_email='maintainers@rus-stack.invalid',
    description='Ultrasound perception: scan conversion, coupling and plausibility gates, U-Net '
                'segmentation, mask features, F* search.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'us_perception = us_perception.node:main',
            'fstar_search = us_perception.fstar_node:main',
        ],
    },
)
